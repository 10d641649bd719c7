"""ament_python package ptc_baxter_sim."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ptc_baxter_sim"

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
    description=("Simulated Baxter right arm with the real robot's joint-command topics"
                 " and behaviours, stepped at 1 kHz."),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "baxter_sim = ptc_baxter_sim.node:main"
        ],
    },
)
