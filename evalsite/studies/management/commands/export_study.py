"""Write a study's answered trials as a tidy CSV or JSON table (one row per trial)."""
import json
import sys

from django.core.management.base import BaseCommand, CommandError

from evalsite.lib import write_out

from ...export import questionnaire_frame, study_design, study_frame
from ...models import Study
from ...recruitment import approvals_frame


class Command(BaseCommand):
    help = "Export a study's raw trials (practice excluded) as CSV or JSON."

    def add_arguments(self, parser):
        parser.add_argument("study", help="study slug")
        parser.add_argument("--format", choices=["csv", "json"], default="csv")
        parser.add_argument("--out", help="file to write (default: standard output)")
        parser.add_argument("--approvals", action="store_true",
                            help="write the approvals list (one row per rater, with codes) instead of the trials")
        parser.add_argument("--questionnaires", action="store_true",
                            help="write the questionnaire answers (one row per rater and question) instead")
        parser.add_argument("--design", action="store_true",
                            help="write the study's kind, design hash and condition list (JSON) instead")
        parser.add_argument("--no-playback", action="store_true", help="leave out the playback-log summary columns")

    def handle(self, *args, **o):
        study = Study.objects.filter(slug=o["study"]).first()
        if study is None:
            known = ", ".join(Study.objects.values_list("slug", flat=True)) or "none"
            raise CommandError(f"no study {o['study']!r} (known: {known})")
        if o["design"]:
            text = json.dumps(study_design(study), indent=1, ensure_ascii=False) + "\n"
            if o["out"]:
                write_out(o["out"], text)
            else:
                sys.stdout.write(text)
            return
        if o["approvals"]:
            frame = approvals_frame(study)
        elif o["questionnaires"]:
            frame = questionnaire_frame(study)
        else:
            frame = study_frame(study, with_playback=not o["no_playback"])
        text = frame.to_csv(index=False) if o["format"] == "csv" else frame.to_json(orient="records", indent=1)
        if o["out"]:
            write_out(o["out"], text)
            self.stderr.write(f"{study.slug}: {len(frame)} rows -> {o['out']}")
        else:
            sys.stdout.write(text)
