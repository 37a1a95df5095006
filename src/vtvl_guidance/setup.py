"""ament_python package vtvl_guidance: builds with colcon and installs editable with pip."""

from setuptools import find_packages, setup

PACKAGE = "vtvl_guidance"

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
    description="Guidance: flight phases, ascent, optimal ignition (5.1), landing trajectory optimisation (5.2).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "vtvl_guidance = vtvl_guidance.node:main",
        ],
    },
)
