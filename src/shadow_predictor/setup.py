from setuptools import find_packages, setup

package_name = "shadow_predictor"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["numpy>=1.26", "scipy>=1.11", "matplotlib>=3.6", "pvlib>=0.10", "filterpy>=1.4",
                      "scikit-image>=0.22", "shapely>=2.0", "glintguard_common"],
    zip_safe=True,
    maintainer="glintguard developers",
    maintainer_email="dev@glintguard.invalid",
    description="Shadows and glint on the water turned into tracked, predicted super-ellipsoid obstacles.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["shadow_predictor_node = shadow_predictor.node:main",
                                      "shadow_segmenter_node = shadow_predictor.node:main_segmenter"]},
)
