from glob import glob

from setuptools import find_packages, setup

PACKAGE = "prr_hardware"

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
    description="Hardware interface of the robot: the UDP protocol to the real-time target and the hardware_bridge node in the plant's place.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hardware_bridge = prr_hardware.bridge_node:main",
        ]
    },
)
