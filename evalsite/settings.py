"""Settings, read from the environment with safe defaults (SQLite, DEBUG off unless asked)."""
import os
from pathlib import Path

import dj_database_url
from django.core.exceptions import ImproperlyConfigured

BASE_DIR = Path(__file__).resolve().parent.parent


def env_bool(name, default=False):
    return os.environ.get(name, str(default)).strip().lower() in ("1", "true", "yes", "on")


def env_list(name, default=""):
    return [item.strip() for item in os.environ.get(name, default).split(",") if item.strip()]


DEBUG = env_bool("DEBUG", False)
# Runtime data (corpus, caches, models, media, SQLite) lives under VPL_VAR, outside the source tree.
VAR_DIR = Path(os.environ.get("VPL_VAR", BASE_DIR / "var"))
HTTPS = env_bool("HTTPS", False)


def _key_from_file(path, create):
    """The signing key kept in ``path``; created (random, mode 0600) when absent and ``create`` is true.

    A laptop run (README commands, ``analyze`` on CSVs) then needs no key invented by hand, and the key
    survives restarts, so sessions stay valid. A deployment behind TLS (HTTPS=1) never gets a key it did
    not provision: there the file must already exist, or SECRET_KEY be set.
    """
    import secrets
    import stat

    path = Path(path)
    if not path.exists():
        if not create:
            raise ImproperlyConfigured(
                f"SECRET_KEY must be set, or the key file {path} must exist, when HTTPS=1 (production); "
                "it is created automatically only outside production")
        path.parent.mkdir(parents=True, exist_ok=True)
        try:  # O_EXCL: two processes starting together never write two different keys
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            pass
        else:
            with os.fdopen(fd, "w") as fh:
                fh.write(secrets.token_urlsafe(50) + "\n")
    if stat.S_IMODE(path.stat().st_mode) & 0o077:
        path.chmod(0o600)  # a key file others can read is a leaked key; keep it to its owner
    key = path.read_text().strip()
    if len(key) < 32:
        raise ImproperlyConfigured(f"the key file {path} holds no usable key (under 32 characters)")
    return key


SECRET_KEY = os.environ.get("SECRET_KEY", "")
if not SECRET_KEY:
    if env_bool("VPL_ALLOW_INSECURE_KEY", False):  # the test suite: a fixed key, nothing written
        SECRET_KEY = "insecure-development-key-do-not-deploy"
    else:
        SECRET_KEY = _key_from_file(VAR_DIR / "secret_key", create=not HTTPS)

# bench/bench_load.py's floor views (evalsite/bench_views.py); off unless the benchmark asks.
BENCH_VIEWS = env_bool("VPL_BENCH_VIEWS", False)

ALLOWED_HOSTS = env_list("ALLOWED_HOSTS", "localhost,127.0.0.1,[::1],testserver")
CSRF_TRUSTED_ORIGINS = env_list("CSRF_TRUSTED_ORIGINS")
SECURE_COOKIES = env_bool("SECURE_COOKIES", not DEBUG and env_bool("HTTPS", False))
SESSION_COOKIE_SECURE = SECURE_COOKIES
CSRF_COOKIE_SECURE = SECURE_COOKIES
# Behind TLS (HTTPS=1) the deploy checks pass: redirect to https, HSTS, and trust the proxy's scheme header.
SECURE_SSL_REDIRECT = env_bool("SECURE_SSL_REDIRECT", HTTPS)
SECURE_HSTS_SECONDS = int(os.environ.get("SECURE_HSTS_SECONDS", 31536000 if HTTPS else 0))
SECURE_HSTS_INCLUDE_SUBDOMAINS = HTTPS
SECURE_HSTS_PRELOAD = env_bool("SECURE_HSTS_PRELOAD", HTTPS)
if HTTPS:
    SECURE_PROXY_SSL_HEADER = ("HTTP_X_FORWARDED_PROTO", "https")
SECURE_CONTENT_TYPE_NOSNIFF = True
# Rater URLs carry the rater's token: the Referer never leaves this site. ("no-referrer" would make
# browsers send "Origin: null" on form posts, which Django's CSRF check refuses.)
SECURE_REFERRER_POLICY = "same-origin"
X_FRAME_OPTIONS = "DENY"

INSTALLED_APPS = [
    "django.contrib.admin",
    "django.contrib.auth",
    "django.contrib.contenttypes",
    "django.contrib.sessions",
    "django.contrib.messages",
    "django.contrib.staticfiles",
    "stimuli",
    "evalsite.studies",
    "evalsite.analysis",
    "channels",
    "evalsite.live",
]

MIDDLEWARE = [
    "django.middleware.security.SecurityMiddleware",
    "evalsite.middleware.SecurityHeadersMiddleware",
    "whitenoise.middleware.WhiteNoiseMiddleware",
    # Sessions, users and messages, except on the paths a rater's token or a stimulus id opens (middleware.py).
    "evalsite.middleware.SessionMiddlewareExceptTokenPaths",
    # The rater's browser picks the language unless the study names one (evalsite.studies.i18n).
    "django.middleware.locale.LocaleMiddleware",
    "django.middleware.common.CommonMiddleware",
    # A rater POST's size and framing, refused before the CSRF check parses a form body (guards.py).
    "evalsite.studies.guards.RaterBodyMiddleware",
    "django.middleware.csrf.CsrfViewMiddleware",
    "evalsite.middleware.AuthenticationMiddlewareExceptTokenPaths",
    "evalsite.middleware.MessageMiddlewareExceptTokenPaths",
    "django.middleware.clickjacking.XFrameOptionsMiddleware",
    "evalsite.middleware.DatabaseUnavailableMiddleware",
]

ROOT_URLCONF = "evalsite.urls"
WSGI_APPLICATION = "evalsite.wsgi.application"

TEMPLATES = [
    {
        "BACKEND": "django.template.backends.django.DjangoTemplates",
        "DIRS": [BASE_DIR / "evalsite" / "templates"],
        "APP_DIRS": True,
        "OPTIONS": {
            "context_processors": [
                "django.template.context_processors.request",
                "django.contrib.auth.context_processors.auth",
                "django.contrib.messages.context_processors.messages",
            ]
        },
    },
    {
        # The trial pages (the one page loaded for every answer), with Django's translation tags:
        # evalsite/studies/jinja.py. page.html, the skeleton every page extends, is in the syntax both share.
        "BACKEND": "django.template.backends.jinja2.Jinja2",
        "NAME": "jinja2",
        "DIRS": [BASE_DIR / "evalsite" / "templates"],
        "APP_DIRS": True,
        "OPTIONS": {"environment": "evalsite.studies.jinja.environment"},
    },
]

DATABASES = {
    "default": dj_database_url.parse(
        os.environ.get("DATABASE_URL", f"sqlite:///{VAR_DIR / 'db.sqlite3'}"), conn_max_age=60
    )
}
if DATABASES["default"]["ENGINE"] == "django.db.backends.sqlite3":
    # WAL lets readers proceed during a write; writers queue on a lock file (vpl.queued_sqlite3) and
    # give up after the timeout with a retryable 503 instead of failing at once.
    DATABASES["default"]["ENGINE"] = "vpl.queued_sqlite3"
    DATABASES["default"]["OPTIONS"] = {
        "timeout": float(os.environ.get("SQLITE_BUSY_TIMEOUT", 20)),
        "transaction_mode": "IMMEDIATE",
        "init_command": "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;",
    }
    # Persistent, as on PostgreSQL: a connection per request pays the open and the PRAGMAs each time, and
    # when it was the database's last open connection its close checkpoints the whole WAL.
    DATABASES["default"]["CONN_MAX_AGE"] = 60
    Path(DATABASES["default"]["NAME"]).parent.mkdir(parents=True, exist_ok=True)

DEFAULT_AUTO_FIELD = "django.db.models.BigAutoField"
AUTH_PASSWORD_VALIDATORS = [
    {"NAME": "django.contrib.auth.password_validation.MinimumLengthValidator"},
]

LANGUAGE_CODE = "en"
LOCALE_PATHS = [BASE_DIR / "locale"]


def _shipped_languages():
    """English, plus every language with a compiled catalog under locale/: a new language is one .po away."""
    from django.conf.locale import LANG_INFO

    codes = sorted(p.parent.parent.name for p in (BASE_DIR / "locale").glob("*/LC_MESSAGES/django.mo"))
    return [("en", "English")] + [(c, LANG_INFO.get(c, {}).get("name_local", c)) for c in codes if c != "en"]


LANGUAGES = _shipped_languages()
TIME_ZONE = "UTC"
USE_I18N = True
USE_TZ = True

STATIC_URL = "static/"
STATIC_ROOT = VAR_DIR / "static"
STORAGES = {
    "default": {"BACKEND": "django.core.files.storage.FileSystemStorage"},
    "staticfiles": {"BACKEND": "whitenoise.storage.CompressedStaticFilesStorage"},
}
MEDIA_ROOT = Path(os.environ.get("MEDIA_ROOT", VAR_DIR / "media"))
STIMULI_ROOT = MEDIA_ROOT / "stimuli"
CORPUS_ROOT = Path(os.environ.get("VPL_CORPUS", VAR_DIR / "corpus"))
LOGIN_URL = "/admin/login/"

LOGGING = {
    "version": 1,
    "disable_existing_loggers": False,
    "formatters": {
        "json": {
            "format": '{"time": "%(asctime)s", "level": "%(levelname)s", "logger": "%(name)s", "message": "%(message)s"}'
        }
    },
    "handlers": {"console": {"class": "logging.StreamHandler", "formatter": "json"}},
    "root": {"handlers": ["console"], "level": os.environ.get("LOG_LEVEL", "INFO")},
}

# Live head (evalsite/live): WebSockets through Django Channels, served by daphne beside the WSGI server (granian).
ASGI_APPLICATION = "evalsite.asgi.application"
# In-memory channel layer (one process) unless a Redis URL is given (several ASGI processes).
LIVE_REDIS_URL = os.environ.get("VPL_LIVE_REDIS_URL", "")
CHANNEL_LAYERS = (
    {"default": {"BACKEND": "channels_redis.core.RedisChannelLayer", "CONFIG": {"hosts": [LIVE_REDIS_URL]}}}
    if LIVE_REDIS_URL else {"default": {"BACKEND": "channels.layers.InMemoryChannelLayer"}}
)
LIVE_PUBLIC = env_bool("VPL_LIVE_PUBLIC", False)  # staff-only unless set
LIVE_MODELS_DIR = Path(os.environ.get("VPL_LIVE_MODELS", VAR_DIR / "models"))
LIVE_HEAD_GLB = VAR_DIR / "live" / "head.glb"
LIVE_MAX_SESSIONS = int(os.environ.get("VPL_LIVE_MAX_SESSIONS", 8))
# Where pages open the live WebSocket: empty means the page's own host, on LIVE_WS_PORT when set
# (daphne beside the WSGI server without a proxy), else the same port (a proxy sends /ws/ to daphne).
LIVE_WS_PORT = os.environ.get("VPL_LIVE_WS_PORT", "")
# three.js comes from the npm registry at setup (evalsite/live/package.json) and is served as static files.
_THREE = BASE_DIR / "evalsite" / "live" / "node_modules" / "three" / "build"
STATICFILES_DIRS = [("live/vendor/three", _THREE)] if _THREE.is_dir() else []
