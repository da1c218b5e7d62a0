from setuptools import find_packages, setup

package_name = "dfaa_altitude"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["numpy>=1.26", "scipy>=1.11", "numba>=0.59", "glintguard_common"],
    zip_safe=True,
    maintainer="glintguard developers",
    maintainer_email="dev@glintguard.invalid",
    description="DFAA: camera footprint, effective observable width and the altitude guidance law.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["dfaa_altitude_node = dfaa_altitude.node:main"]},
)
