import subprocess
import sys
from pathlib import Path

from django.core.management import call_command
from django.db import connection

ROOT = Path(__file__).resolve().parents[2]


def test_models_and_migrations_agree():
    proc = subprocess.run([sys.executable, "manage.py", "makemigrations", "--check", "--dry-run"],
                          cwd=ROOT, capture_output=True, text=True,
                          env={"PATH": "/usr/bin:/bin", "VPL_ALLOW_INSECURE_KEY": "1", "DJANGO_SETTINGS_MODULE": "evalsite.settings"})
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_every_migration_unapplies_and_reapplies_cleanly(transactional_db):
    # Backwards to zero and forwards again on the suite's own backend (SQLite or PostgreSQL).
    for app in ("studies", "analysis", "stimuli"):
        call_command("migrate", app, "zero", verbosity=0)
    call_command("migrate", verbosity=0)
    tables = set(connection.introspection.table_names())
    assert {"studies_response", "studies_trial", "stimuli_stimulus"} <= tables
