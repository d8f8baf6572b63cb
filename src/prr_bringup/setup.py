from glob import glob

from setuptools import find_packages, setup

PACKAGE = "prr_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="prr developers",
    maintainer_email="prr@example.org",
    description="Bring-up of the prr graph: the graph description, the launch file, the bringup tool and the component container.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "bringup = prr_bringup.bringup:main",
            "prr_container = prr_bringup.container:main",
        ]
    },
)
