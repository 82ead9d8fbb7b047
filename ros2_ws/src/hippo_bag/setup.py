from setuptools import find_packages, setup

package_name = "hippo_bag"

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
    description="MCAP recording and bag analysis of the hippo suite",
    license="Apache-2.0",
    entry_points={"console_scripts": ["recorder = hippo_bag.recorder_node:main",
                                      "analyze = hippo_bag.analyze_cli:main"]},
)
