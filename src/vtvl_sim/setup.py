"""ament_python package vtvl_sim: builds with colcon and installs editable with pip."""

from setuptools import find_packages, setup

PACKAGE = "vtvl_sim"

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
    description="6-DOF VTVL model-rocket plant with sensors, and the lockstep sim node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["vtvl_sim = vtvl_sim.node:main"],
    },
)
