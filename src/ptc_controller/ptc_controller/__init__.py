"""Clipped prescribed-time trajectory-tracking controller for Baxter's right arm (Pinocchio)."""

from pathlib import Path


def default_config_path() -> Path:
    """The installed parameter file (share/ptc_controller/config), or the source tree's."""
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory("ptc_controller"))
        if (installed / "config" / "pt_controller.yaml").is_file():
            return installed / "config" / "pt_controller.yaml"
    except (ImportError, LookupError, ValueError, OSError):  # not in an ament environment
        pass
    return Path(__file__).resolve().parents[1] / "config" / "pt_controller.yaml"
