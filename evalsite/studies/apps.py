from django.apps import AppConfig


def studies_with_raters(stimulus_set) -> list[str]:
    """The studies whose raters were given trials from ``stimulus_set``: its stimuli must stay as they are."""
    from .models import Study

    slugs = Study.objects.filter(stimulus_set=stimulus_set, raters__isnull=False).distinct().values_list("slug", flat=True)
    return [f"study {slug}" for slug in sorted(slugs)]


class StudiesConfig(AppConfig):
    name = "evalsite.studies"
    label = "studies"

    def ready(self):
        from stimuli.usage import register_set_users

        register_set_users(studies_with_raters)
