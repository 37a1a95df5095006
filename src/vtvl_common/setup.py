"""ament_python package vtvl_common: builds with colcon and installs editable with pip."""

from setuptools import find_packages, setup

PACKAGE = "vtvl_common"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="VTVL SIL maintainers",
    maintainer_email="maintainers@vtvl-sil.invalid",
    description="Shared ROS-free math and parameter schemas; the one ROS message conversion module.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
