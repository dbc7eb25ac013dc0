"""What may name a stimulus set (plain Python: study files are checked with it before Django is set up)."""

SLUG_CHARS = frozenset("abcdefghijklmnopqrstuvwxyz0123456789-_")   # a set's name and a study's slug
SET_NAME_MAX = 50   # StimulusSet.name's length


def set_name_problem(name: object) -> str:
    """Why ``name`` cannot name a stimulus set, or "" when it can: the name becomes file names (the set's
    manifest and lock) and URL parts, so it is a slug, as the study's is."""
    if not isinstance(name, str) or not name:
        return "a stimulus set's name is required"
    if not set(name) <= SLUG_CHARS or len(name) > SET_NAME_MAX:
        return (f"{name[:60]!r} is not a stimulus set name: use 1-{SET_NAME_MAX} lower-case letters, digits, "
                "'-' and '_'")
    return ""
