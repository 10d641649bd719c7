"""ament_python package ptc_msgs_util."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ptc_msgs_util"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PTC Robotics",
    maintainer_email="engineering@ptc-robotics.example.com",
    description=("Shared Baxter description, arm model, message conversions, MCAP"
                 " recording and offline analysis for the prescribed-time controller suite."),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = ptc_msgs_util.ros.recorder:main",
            "live_view = ptc_msgs_util.ros.live_view:main",
        ],
    },
)
