from setuptools import find_packages, setup

PACKAGE = "amb_controller_node"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="Controller node of AMB HIL (thin rclpy adapter over amb_core).",
    license="Apache-2.0",
    entry_points={"console_scripts": ["controller = amb_controller_node.controller:main"]},
)
