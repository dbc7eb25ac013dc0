"""manage.py dump_study SLUG: write a study back as its study file."""

from django.core.management.base import BaseCommand, CommandError

from evalsite.lib import write_out

from ...models import Study
from ...studyfile import dump_study


class Command(BaseCommand):
    help = ("Write the study file of a study: the file last loaded while it still describes the study, "
            "else the canonical form (every option written out).")

    def add_arguments(self, parser):
        parser.add_argument("slug")
        parser.add_argument("--out", help="write here instead of standard output")
        parser.add_argument("--canonical", action="store_true",
                            help="every option written out, even when the last loaded file still describes the study")
        parser.add_argument("--with-codes", action="store_true",
                            help="include the completion and screen-out codes (left out by default: they are secrets)")

    def handle(self, *args, **o):
        study = Study.objects.select_related("stimulus_set").filter(slug=o["slug"]).first()
        if study is None:
            known = ", ".join(Study.objects.values_list("slug", flat=True)) or "none"
            raise CommandError(f"no study {o['slug']!r} (studies: {known})")
        text = dump_study(study, with_codes=o["with_codes"], canonical=o["canonical"])
        if o["out"]:
            write_out(o["out"], text)
            self.stdout.write(f"{study.slug}: written to {o['out']}")
        else:
            self.stdout.write(text, ending="")
