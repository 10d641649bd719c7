"""ament_python package ptc_bringup."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ptc_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.json")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PTC Robotics",
    maintainer_email="engineering@ptc-robotics.example.com",
    description="The ptc command line: offline closed loop, demo launcher, bag analysis.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ptc = ptc_bringup.cli:main"
        ],
    },
)
