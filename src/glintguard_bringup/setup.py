from glob import glob

from setuptools import find_packages, setup

package_name = "glintguard_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/rviz", glob("rviz/*.rviz")),
    ],
    install_requires=["setuptools"],
    entry_points={"console_scripts": ["glintguard_suite = glintguard_bringup.node:main",
                                      "glintguard_footprint = glintguard_bringup.footprint:main"]},
    zip_safe=True,
    maintainer="glintguard developers",
    maintainer_email="dev@glintguard.invalid",
    description="Launch file, parameter YAML and RViz configuration of the glintguard node suite.",
    license="Apache-2.0",
)
