"""ament_python package ptc_tools."""

from setuptools import find_packages, setup

PACKAGE = "ptc_tools"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PTC Robotics",
    maintainer_email="engineering@ptc-robotics.example.com",
    description="Load generators, baselines and benchmarks of the suite (ptc bench).",
    license="Apache-2.0",
    entry_points={
        # ptc's command line adds the commands of this group (ptc_bringup.cli).
        "ptc.commands": [
            "bench = ptc_tools.bench"
        ],
    },
)
