from setuptools import find_packages, setup

package_name = "hippo_bringup"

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
    description="Bring-up of the hippo suite: the launcher behind scripts/launch.sh",
    license="Apache-2.0",
)
