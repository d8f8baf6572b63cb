from glob import glob

from setuptools import find_packages, setup

PACKAGE = "prr_fts"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="prr developers",
    maintainer_email="prr@example.org",
    description="Contact metrics from a force-torque sensor (ISO/TS 15066): the fts_evaluator node and its pure core.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "fts_evaluator = prr_fts.fts_node:main",
        ]
    },
)
