# The Python package `sterling` lives in training/; catkin_python_setup() reads this file so that
# the devel space's setup.bash puts it (and the compiled sterling._core) on the Python path, and
# `make install` installs it. The devel space relays the top-level package only (catkin skips
# dotted names); the install needs every subpackage (sterling.sim, sterling.data, ...) listed.
from setuptools import find_packages, setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=find_packages("training", include=["sterling", "sterling.*"]),
                                 package_dir={"": "training"}))
