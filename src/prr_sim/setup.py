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
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="prr developers",
    maintainer_email="prr@example.org",
    description="MuJoCo plant of the planar 3-RRR robot: MJCF generated from prr_model, lockstep and real-time ROS node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "mujoco_plant = prr_sim.plant_node:main",
            "bringup = prr_sim.bringup:main",
            "prr_container = prr_sim.container:main",
            "demo = prr_sim.demo:main",
            "fts_evaluator = prr_sim.fts_node:main",
            "prr_bag = prr_sim.bag:main",
            "udp_device = prr_sim.udp_device:main",
            "bridge_demo = prr_sim.bridge_demo:main",
            "visualizer = prr_sim.visualizer_node:main",
        ]
    },
)
