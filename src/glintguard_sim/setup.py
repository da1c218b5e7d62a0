from setuptools import find_packages, setup

package_name = "glintguard_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"glintguard_sim.world": ["mission.schema.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["numpy>=1.26", "scipy>=1.11", "numba>=0.59", "matplotlib>=3.6", "tqdm>=4.60", "glintguard_common",
                      "ifds_planner", "shadow_predictor", "dfaa_altitude", "sim_bridge", "rosbags>=0.10",
                      "distributed>=2023.1", "shapely>=2.0", "rasterio>=1.3", "jsonschema>=4.17"],
    zip_safe=True,
    maintainer="glintguard developers",
    maintainer_email="dev@glintguard.invalid",
    description="Scenarios, closed-loop simulation, campaigns, plots and the glintguard CLI.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["glintguard = glintguard_sim.cli:main",
                                    "shadow_camera_node = glintguard_sim.node:main"]},
)
