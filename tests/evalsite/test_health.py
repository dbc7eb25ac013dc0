from unittest import mock

from django.db.utils import OperationalError


def test_health_reports_ok_with_database_vendor(client, db):
    from django.db import connection

    resp = client.get("/health/")
    assert resp.status_code == 200
    assert resp.json() == {"status": "ok", "database": connection.vendor}


def test_health_is_503_when_the_database_is_down(client, db):
    with mock.patch("evalsite.views.connection.cursor", side_effect=OperationalError("down")):
        resp = client.get("/health/")
    assert resp.status_code == 503
    assert resp.json()["status"] == "error"
