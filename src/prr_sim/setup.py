from glob import glob

from setuptools import find_packages, setup

PACKAGE = "prr_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/scenarios", glob("scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="prr developers",
    maintainer_email="prr@example.org",
    description="MuJoCo plant of the planar 3-RRR robot (MJCF generated from prr_model; lockstep and real-time node), contact partners, scenarios, and the simulated UDP target.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "mujoco_plant = prr_sim.plant_node:main",
            "udp_device = prr_sim.udp_device:main",
        ]
    },
)
