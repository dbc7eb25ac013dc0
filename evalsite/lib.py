"""Small helpers shared by the site's apps."""
import argparse
import math
from pathlib import Path

from django.contrib.admin.views.decorators import staff_member_required
from django.core.management.base import CommandError

from synthesis.io import atomic_write

# Migrations name evalsite.lib.opaque_id as a field default; the function itself lives in vpl.ids.
from vpl.ids import opaque_id

staff_required = staff_member_required

__all__ = ["finite", "opaque_id", "out_folder", "staff_required", "whole", "write_out"]


# A management command's --out, written whole or not at all, with a CommandError (not a traceback) naming
# the path when it cannot be: a folder in its place, a file where a folder must be, no permission.
def write_out(path: str | Path, text: str, option: str = "--out") -> None:
    try:
        with atomic_write(Path(path), "w", encoding="utf-8") as handle:
            handle.write(text)
    except OSError as error:
        raise CommandError(f"{option} {path}: cannot write there ({error.strerror or error})") from None


def out_folder(path: str | Path, option: str = "--out") -> Path:
    """``path`` as a folder that exists (made if need be), or a CommandError saying why it cannot be."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise CommandError(f"{option} {path}: is a file; give a folder to write into")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise CommandError(f"{option} {path}: cannot make the folder ({error.strerror or error})") from None
    return folder


def whole(low: int, high: int):
    """An argparse type: a whole number in low..high (argparse names the option when it refuses)."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in {low}..{high}, got {value}")
        return value
    return parse


def finite(low: float, high: float = math.inf):
    """An argparse type: a finite number in low..high (not nan, which would switch a screen off unannounced)."""
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not (math.isfinite(value) and low <= value <= high):
            raise argparse.ArgumentTypeError(f"must be a finite number in {low:g}..{high:g}, got {text!r}")
        return value
    return parse
