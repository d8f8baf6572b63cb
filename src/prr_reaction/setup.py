from glob import glob

from setuptools import find_packages, setup

PACKAGE = "prr_reaction"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["models/*.npz", "models/*.csv", "models/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="prr developers",
    maintainer_email="prr@example.org",
    description="Reactive motion planner and collision/clamping classifiers.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "reactive_planner = prr_reaction.planner_node:main",
            "clamping_classifier = prr_reaction.classifier_node:main",
        ]
    },
)
