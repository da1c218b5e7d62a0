from setuptools import find_packages, setup

package_name = "sim_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["numpy>=1.26", "scipy>=1.11", "pymavlink>=2.4.40", "shapely>=2.0",
                      "glintguard_common"],
    zip_safe=True,
    maintainer="glintguard developers",
    maintainer_email="dev@glintguard.invalid",
    description="MAVLink bridge (pymavlink) to PX4 and ArduPilot, and a MAVLink vehicle simulator.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["sim_bridge_node = sim_bridge.node:main"]},
)
