from setuptools import find_packages, setup

package_name = "hippo_viewer"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hippo developers",
    maintainer_email="hippo@example.org",
    description="Watching a hippo run: Foxglove Studio screenshots of a bag (scripts/view.sh) and the live "
                "Foxglove WebSocket node (scripts/launch.sh --live)",
    license="Apache-2.0",
    entry_points={"console_scripts": ["live = hippo_viewer.live_node:main"]},
)
