from setuptools import find_packages, setup

PACKAGE = "prr_bag"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="prr developers",
    maintainer_email="prr@example.org",
    description="MCAP bags as rosbag2 writes them: the recorder, reading, repair, plots, replay and animation (the prr_bag tool).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "prr_bag = prr_bag.cli:main",
        ]
    },
)
