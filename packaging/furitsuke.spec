# PyInstaller spec for Furitsuke: one folder (--onedir) holding the program.
#
#   pyinstaller --noconfirm --clean packaging/furitsuke.spec   (from the repository root)
#
# Output: dist/furitsuke/furitsuke[.exe]. Only portable paths are used here
# (os.path, PyInstaller's collect_* helpers, sys.platform), so the same spec
# builds on Linux, Windows and macOS.
import os
import sys

from PyInstaller.utils.hooks import collect_data_files, collect_dynamic_libs, collect_submodules

ROOT = os.path.abspath(os.path.join(SPECPATH, os.pardir))  # noqa: F821 - SPECPATH is set by PyInstaller

# Our own packages: the CLI modules are imported by name (importlib), so
# list every submodule explicitly.
hiddenimports = collect_submodules("engine") + collect_submodules("app")
# PyOpenGL picks its platform module at run time (GLX, EGL, WGL, CGL).
hiddenimports += collect_submodules("OpenGL.platform") + collect_submodules("OpenGL.arrays")
# librosa loads its submodules lazily (lazy_loader + .pyi stubs).
hiddenimports += collect_submodules("librosa")
hiddenimports += ["sounddevice", "soundfile", "scipy.signal", "scipy.ndimage", "scipy.interpolate",
                  "sqlite3", "PySide6.QtSvg", "PySide6.QtOpenGL", "PySide6.QtOpenGLWidgets"]

datas = collect_data_files("librosa")  # includes the lazy-loader .pyi stubs and example index
datas += collect_data_files("pyqtgraph", excludes=["**/examples/*"])
datas += collect_data_files("soundfile")  # _soundfile_data: libsndfile on Windows/macOS wheels
datas += collect_data_files("sounddevice")
datas += collect_data_files("_soundfile_data") + collect_data_files("_sounddevice_data")
datas.append((os.path.join(ROOT, "app", "resources"), os.path.join("app", "resources")))  # icons, shaders

binaries = collect_dynamic_libs("_soundfile_data") + collect_dynamic_libs("_sounddevice_data")
binaries += collect_dynamic_libs("llvmlite")

# Qt modules the editor does not use (the dev machine also has the full
# PySide6 with WebEngine; none of it belongs in the package).
_QT_UNUSED = [
    "Qt3DAnimation", "Qt3DCore", "Qt3DExtras", "Qt3DInput", "Qt3DLogic", "Qt3DRender",
    "QtBluetooth", "QtCharts", "QtConcurrent", "QtDataVisualization", "QtDesigner", "QtGraphs",
    "QtGraphsWidgets", "QtHelp", "QtHttpServer", "QtLocation", "QtMultimedia", "QtMultimediaWidgets",
    "QtNetworkAuth", "QtNfc", "QtPdf", "QtPdfWidgets", "QtPositioning", "QtQml", "QtQuick",
    "QtQuick3D", "QtQuickControls2", "QtQuickWidgets", "QtRemoteObjects", "QtScxml", "QtSensors",
    "QtSerialBus", "QtSerialPort", "QtSpatialAudio", "QtSql", "QtStateMachine", "QtTextToSpeech",
    "QtUiTools", "QtWebChannel", "QtWebEngineCore", "QtWebEngineQuick", "QtWebEngineWidgets",
    "QtWebSockets", "QtWebView", "QtXml", "QtAxContainer", "QtCanvasPainter",
]
excludes = ["PySide6." + m for m in _QT_UNUSED] + [
    "tkinter", "matplotlib", "IPython", "jupyter", "notebook", "pytest", "pytestqt", "xdist",
    "PyQt5", "PyQt6", "pyqtgraph.examples", "pyqtgraph.opengl", "pyqtgraph.jupyter", "cupy", "torch",
    "tensorflow", "sklearn", "pandas", "mir_eval", "bvhio", "PIL", "cryptography",
]

icon = None
if sys.platform.startswith("win"):
    icon = os.path.join(ROOT, "app", "resources", "icons", "furitsuke.ico")
elif sys.platform == "darwin":
    icon = os.path.join(ROOT, "app", "resources", "icons", "furitsuke.icns")
if icon and not os.path.isfile(icon):
    icon = None

a = Analysis(  # noqa: F821 - the spec namespace provides Analysis, PYZ, EXE, COLLECT
    [os.path.join(ROOT, "packaging", "furitsuke_main.py")],
    pathex=[ROOT],
    binaries=binaries,
    datas=datas,
    hiddenimports=hiddenimports,
    hookspath=[],
    runtime_hooks=[],
    excludes=excludes,
    noarchive=False,
)


# Qt libraries and plugins the editor never loads, which hooks still pull in
# through plugin dependencies (virtual keyboard -> Qt Quick, PDF image format,
# the GTK theme -> the build machine's GTK stack, embedded-Linux platforms).
_DROP = (
    "Qt6Quick", "Qt6Qml", "Qt6Pdf", "Qt6VirtualKeyboard", "QtWebEngine", "qtwebengine",
    "libqtvirtualkeyboardplugin", "libqpdf", "libqgtk3", "egldeviceintegrations", "libqeglfs",
    "Qt6EglFS", "libqlinuxfb", "libqvnc", "libqvkkhrdisplay",
)


def _wanted(entry):
    dest = entry[0].replace("\\", "/")
    if any(key in dest for key in _DROP):
        return False
    return not ("/translations/" in dest and "qtbase" not in dest)


a.binaries = [entry for entry in a.binaries if _wanted(entry)]
a.datas = [entry for entry in a.datas if _wanted(entry)]

pyz = PYZ(a.pure)  # noqa: F821

exe = EXE(  # noqa: F821
    pyz,
    a.scripts,
    [],
    exclude_binaries=True,
    name="furitsuke",
    debug=False,
    strip=False,
    upx=False,
    console=True,  # the command line (furitsuke library ..., --smoke-test) prints to the terminal
    icon=icon,
)

coll = COLLECT(  # noqa: F821
    exe,
    a.binaries,
    a.datas,
    strip=False,
    upx=False,
    name="furitsuke",
)
