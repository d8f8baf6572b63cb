from glob import glob

from setuptools import find_packages, setup

PACKAGE = "prr_experiments"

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
    description="The paper's experiments offline: the in-process loop, the classifier data set and training, the campaigns, calibration, and the demos.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "demo = prr_experiments.demo:main",
            "bridge_demo = prr_experiments.bridge_demo:main",
        ]
    },
)
