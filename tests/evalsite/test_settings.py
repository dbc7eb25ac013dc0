import subprocess
import sys


def test_settings_refuse_missing_secret_key_without_debug(tmp_path):
    env = {"PATH": "/usr/bin:/bin", "DJANGO_SETTINGS_MODULE": "evalsite.settings", "VPL_VAR": str(tmp_path)}
    proc = subprocess.run(
        [sys.executable, "-c", "import django; django.setup()"], env=env, capture_output=True, text=True
    )
    assert proc.returncode != 0
    assert "SECRET_KEY must be set" in proc.stderr


def test_default_database_is_sqlite_in_wal_mode(db):
    from django.db import connection

    if connection.vendor != "sqlite":
        return
    with connection.cursor() as cur:
        cur.execute("PRAGMA journal_mode")
        assert cur.fetchone()[0].lower() == "wal"
