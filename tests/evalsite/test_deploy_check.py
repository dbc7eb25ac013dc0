import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run_check(tmp_path, **extra):
    env = {
        "PATH": "/usr/bin:/bin",
        "VPL_VAR": str(tmp_path),
        "SECRET_KEY": "x" * 20 + "-a-long-random-production-secret-key-0123456789",
        "DEBUG": "0",
        "ALLOWED_HOSTS": "study.example.org",
        **extra,
    }
    return subprocess.run(
        [sys.executable, "manage.py", "check", "--deploy", "--fail-level", "WARNING"],
        cwd=ROOT, env=env, capture_output=True, text=True,
    )


def test_check_deploy_is_clean_behind_https(tmp_path):
    proc = run_check(tmp_path, HTTPS="1")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "no issues" in proc.stdout


def test_check_deploy_warns_without_https(tmp_path):
    proc = run_check(tmp_path)
    assert proc.returncode != 0
    assert "security.W008" in proc.stdout + proc.stderr  # SECURE_SSL_REDIRECT
