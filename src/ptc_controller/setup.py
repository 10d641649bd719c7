"""ament_python package ptc_controller."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "ptc_controller"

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
    description=("Clipped prescribed-time trajectory-tracking controller node for"
                 " Baxter's right arm (Pinocchio dynamics)."),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "pt_controller = ptc_controller.node:main"
        ],
    },
)
