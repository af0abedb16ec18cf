"""Imported first by the plotting scripts: when the python3 on PATH has no
matplotlib (a pyenv or venv Python, say), the script runs again under
Debian's /usr/bin/python3, which has the python3-matplotlib that
scripts/deps.sh installs; without either it says what to install."""
import os
import sys

try:
    import matplotlib  # noqa: F401
except ImportError:
    debian = "/usr/bin/python3"
    if os.path.realpath(sys.executable) != os.path.realpath(debian) and os.access(debian, os.X_OK):
        os.execv(debian, [debian] + sys.argv)
    sys.exit(f"{os.path.basename(sys.argv[0])}: needs matplotlib: apt-get install python3-matplotlib "
             "(./scripts/deps.sh installs it)")
