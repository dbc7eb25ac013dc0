"""python manage.py analyze --ratings FILE.csv --preferences FILE.csv --out DIR: the report from CSV files."""
from django.core.management.base import BaseCommand, CommandError

from evalsite.analysis.preferences import TIE_RULES
from evalsite.analysis.report import build_report
from evalsite.analysis.screening import ScreeningRules
from evalsite.analysis.tables import TableError, read_preferences_csv, read_ratings_csv


class Command(BaseCommand):
    help = ("Run the statistics on tidy CSV files (this platform's export or another tool's) and write report.html, "
            "report.pdf, results.json, tables/*.csv and plots/ under --out.")

    def add_arguments(self, parser):
        parser.add_argument("--ratings", help="CSV with at least rater,sentence,condition,score,mismatched")
        parser.add_argument("--preferences", help="CSV with at least rater,sentence,left,right,chosen")
        parser.add_argument("--out", required=True, help="output folder")
        parser.add_argument("--exclude-screened", action="store_true",
                            help="make the screened rater set the primary analysis (both are always computed)")
        parser.add_argument("--seed", type=int, default=0, help="seed of the rater bootstrap (recorded in the output)")
        parser.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples")
        parser.add_argument("--label", default="", help='what the data are, e.g. "synthetic corpus demo-2012"; '
                            'a label containing "synthetic" marks the report synthetic')
        parser.add_argument("--synthetic", action="store_true", help="mark the report as synthetic data")
        parser.add_argument("--tie-rule", choices=TIE_RULES, default="exclude")
        defaults = ScreeningRules()
        parser.add_argument("--max-attention-failures", type=int, default=defaults.max_attention_failures)
        parser.add_argument("--min-score-sd", type=float, default=defaults.min_score_sd)
        parser.add_argument("--min-median-rt-ms", type=float, default=defaults.min_median_rt_ms)
        parser.add_argument("--max-playback-failure-rate", type=float, default=defaults.max_playback_failure_rate)

    def handle(self, *args, **opts):
        if not opts["ratings"] and not opts["preferences"]:
            raise CommandError("give --ratings FILE.csv, --preferences FILE.csv or both")
        try:
            ratings = read_ratings_csv(opts["ratings"]) if opts["ratings"] else None
            preferences = read_preferences_csv(opts["preferences"]) if opts["preferences"] else None
        except TableError as exc:
            raise CommandError(str(exc)) from None
        rules = ScreeningRules(opts["max_attention_failures"], opts["min_score_sd"], opts["min_median_rt_ms"],
                               opts["max_playback_failure_rate"])
        html = build_report(ratings, preferences, opts["out"], label=opts["label"], seed=opts["seed"],
                            synthetic=True if opts["synthetic"] else None, exclude_screened=opts["exclude_screened"],
                            tie_rule=opts["tie_rule"], rules=rules, n_boot=opts["bootstrap"])
        self.stdout.write(f"wrote {html}")
