# The Python package `sterling` lives in training/; catkin_python_setup() reads this file so that
# the devel space's setup.bash puts it (and the compiled sterling._core) on the Python path.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["sterling"], package_dir={"": "training"}))
