"""The model layers must stay importable without Qt: only the app imports it."""

from __future__ import annotations

import json
import subprocess
import sys

QT_PREFIXES = ("PySide6", "shiboken6", "pyqtgraph")


def test_model_packages_do_not_load_qt():
    code = (
        "import json, sys\n"
        "import eyes_of_gui.flow, eyes_of_gui.protocol, eyes_of_gui.sim, eyes_of_gui.recording\n"
        "import pkgutil, importlib\n"
        "for pkg in (eyes_of_gui.flow, eyes_of_gui.protocol, eyes_of_gui.sim,\n"
        "            eyes_of_gui.recording):\n"
        "    for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + '.'):\n"
        "        if info.name.endswith('__main__') or '.experiments_plot' in info.name:\n"
        "            continue\n"
        "        importlib.import_module(info.name)\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    loaded = json.loads(result.stdout)
    qt = [name for name in loaded if name.split(".")[0] in QT_PREFIXES]
    assert qt == []
