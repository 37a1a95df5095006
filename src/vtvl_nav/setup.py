"""ament_python package vtvl_nav: builds with colcon and installs editable with pip."""

from setuptools import find_packages, setup

PACKAGE = "vtvl_nav"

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
    description="Navigation: the paper's RIEKF, quaternion EKF, InEKF on SE2(3), UKF; pad alignment; nav nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "vtvl_nav_riekf = vtvl_nav.nodes.riekf:main",
            "vtvl_nav_ekf = vtvl_nav.nodes.ekf:main",
            "vtvl_nav_inekf = vtvl_nav.nodes.inekf:main",
            "vtvl_nav_ukf = vtvl_nav.nodes.ukf:main",
            "vtvl_nav_truth = vtvl_nav.nodes.truth:main",
        ],
    },
)
