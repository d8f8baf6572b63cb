from setuptools import find_packages, setup

PACKAGE = "prr_runtime"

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
    description="Node runtime of the prr graph: parameter declaration, QoS-aware publishers and subscriptions, the in-process bus, diagnostics, and the pure fault rules (sample gate, liveliness, source guard).",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
