"""ament_python package ptc_trajectory."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ptc_trajectory"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PTC Robotics",
    maintainer_email="engineering@ptc-robotics.example.com",
    description=("Pick-and-place joint reference for Baxter's right arm, as C2"
                 " piecewise-quintic trajectory_msgs."),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "pick_and_place = ptc_trajectory.node:main"
        ],
    },
)
