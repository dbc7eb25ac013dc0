"""Small helpers shared by the site's apps."""
import secrets

from django.contrib.admin.views.decorators import staff_member_required


def opaque_id(nbytes=16):
    """An unguessable URL-safe id (128 bits by default) that reveals nothing about what it names."""
    return secrets.token_urlsafe(nbytes)


staff_required = staff_member_required
