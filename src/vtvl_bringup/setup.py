"""ament_python package vtvl_bringup: builds with colcon and installs editable with pip."""

import os

from setuptools import find_packages, setup

PACKAGE = "vtvl_bringup"


def _tree(src):
    out = {}
    for root, _dirs, files in os.walk(src):
        if files:
            out.setdefault(os.path.join("share", PACKAGE, root), []).extend(os.path.join(root, f) for f in files)
    return list(out.items())


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        *_tree("config"),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="VTVL SIL maintainers",
    maintainer_email="maintainers@vtvl-sil.invalid",
    description="Graph launcher, MCAP recorder and player, in-process runner, plots and configs.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "vtvl_recorder = vtvl_bringup.record.recorder_node:main",
            "vtvl_player = vtvl_bringup.record.player_node:main",
            "vtvl_open_loop = vtvl_bringup.launch.open_loop_node:main",
        ],
    },
)
