from setuptools import find_packages, setup

package_name = "hippo_core"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["data/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["hippo_core/data/hippocampus.yaml", "hippo_core/data/hippo3.yaml",
                                                 "hippo_core/data/gains.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hippo developers",
    maintainer_email="hippo@example.org",
    description="ROS-free science core of the hippo suite: model, actuators, laws, references, steps, metrics",
    license="Apache-2.0",
)
