"""python manage.py analyze --ratings FILE.csv --preferences FILE.csv --out DIR: the report from CSV files."""
import json
import math
from pathlib import Path

from django.core.management.base import BaseCommand, CommandError

from evalsite.analysis.preferences import TIE_RULES
from evalsite.analysis.report import build_report, computed, not_computed
from evalsite.analysis.screening import ScreeningRules
from evalsite.analysis.tables import TableError, read_csv_table
from evalsite.lib import finite, out_folder, whole


def read_conditions_file(path):
    """The study's design from ``path``: a study file (YAML: ``kind``, ``design.conditions``, the kind's pairs and
    scale; its design hash when the studies app can compute it) or a plain list of conditions (YAML or JSON).
    A study file without a list of conditions (``conditions: all``, or none given) takes them from the data."""
    import yaml

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = yaml.safe_load(text)
    except FileNotFoundError:
        raise CommandError(f"--conditions {path}: no such file") from None
    except OSError as exc:
        raise CommandError(f"--conditions {path}: cannot read it ({exc.strerror or exc})") from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise CommandError(f"--conditions {path}: not YAML or JSON ({exc})") from None
    if isinstance(data, list):
        return {"conditions": _conditions(data, path, "")}
    design = data.get("design") if isinstance(data, dict) else None
    if not isinstance(design, dict):
        raise CommandError(f"--conditions {path}: expected a list of conditions or a study file with a design "
                           "mapping")
    kind = str(data.get("kind", ""))
    section = design.get(kind) if isinstance(design.get(kind), dict) else {}
    out = {"kind": kind, "pairs": section.get("pairs")}
    conditions = design.get("conditions", "all")
    if conditions != "all":
        out["conditions"] = _conditions(conditions, path, "design.conditions")
    scale = section.get("scale")
    if isinstance(scale, dict) and {"min", "max"} <= set(scale):
        ends = [scale[end] for end in ("min", "max")]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in ends) \
                or ends[0] >= ends[1]:
            raise CommandError(f"--conditions {path}: design.{kind}.scale: min and max must be numbers, min below "
                               f"max, got {ends[0]!r} and {ends[1]!r}")
        out["score_range"] = (float(ends[0]), float(ends[1]))
    if kind == "acr":
        out["score_range"] = (1.0, 5.0)
    out["design_hash"], out["design_hash_problem"] = _design_hash(text, path)
    return out


def _conditions(conditions, path, key):
    """The list of conditions as given (names, or mappings with a name), or a CommandError naming the entry."""
    where = f"{key}" if key else "the list"
    if not isinstance(conditions, list):
        raise CommandError(f"--conditions {path}: {where}: expected a list of conditions, got {conditions!r:.60}")
    for i, c in enumerate(conditions):
        name = c.get("name") if isinstance(c, dict) else c
        if not isinstance(name, str) or not name.strip():
            raise CommandError(f"--conditions {path}: {where}[{i}]: a condition is a name or a mapping with a "
                               f"name (quote names YAML reads as numbers or true/false), got {c!r:.60}")
        if isinstance(c, dict) and not isinstance(c.get("order", 0), int):
            raise CommandError(f"--conditions {path}: {where}[{i}].order: must be a whole number, got {c['order']!r}")
    return conditions


def _design_hash(text, path):
    """(hash, warning): the design hash as the studies app computes it (``studyfile.load_text(...).design_hash``),
    or '' and why not (an older studies app, or a file it does not accept: the analysis still runs)."""
    from evalsite.studies import studyfile

    if not hasattr(studyfile, "load_text"):
        return "", "the studies app cannot read study files here"
    try:
        spec = studyfile.load_text(text, source=str(path))
        return str(spec.design_hash), ""
    except Exception as exc:  # the studies app's own validation error (it names the key and the line)
        return "", str(exc)


class Command(BaseCommand):
    help = ("Run the statistics on tidy CSV files (this platform's export or another tool's) and write report.html, "
            "report.pdf, results.json, tables/*.csv and plots/ under --out.")

    def add_arguments(self, parser):
        parser.add_argument("--ratings", help="CSV with at least rater,item (or sentence),condition,score")
        parser.add_argument("--preferences", help="CSV with at least rater,item (or sentence),left,right,chosen")
        parser.add_argument("--mushra", help="CSV with rater,trial_index,item,condition,score (0-100)[,role]")
        parser.add_argument("--cmos", help="CSV with rater,item,left,right,score (-3..3, right relative to left)")
        parser.add_argument("--questionnaire", help="CSV with rater,questionnaire,question,answer[,value]")
        parser.add_argument("--conditions", metavar="FILE",
                            help="the study file (YAML) or a list of conditions {name, display, order, role}: their "
                                 "order and display names (default: from the data, first appearance)")
        parser.add_argument("--score-range", nargs=2, type=finite(-1e9, 1e9), metavar=("LOW", "HIGH"),
                            help="the rating scale (default: the study file's; 0-5 for the paper's conditions)")
        parser.add_argument("--study", action="append", default=[], metavar="SLUG",
                            help="analyse a study in the database instead of CSV (repeat for a rating and a "
                                 "preference study); labelled from its stimulus set and raters")
        parser.add_argument("--out", required=True, help="output folder")
        primary = parser.add_mutually_exclusive_group()
        primary.add_argument("--exclude-screened", dest="exclude_screened", action="store_const", const=True,
                             help="make the screened rater set the primary analysis (both are always computed; "
                                  "the default for MUSHRA, ACR and CMOS studies, whose standards say so)")
        primary.add_argument("--all-raters", dest="exclude_screened", action="store_const", const=False,
                             help="make every rater the primary analysis (the default for other studies)")
        parser.add_argument("--seed", type=whole(0, 2**63 - 1), default=0, help="seed of the rater bootstrap (recorded in the output)")
        parser.add_argument("--bootstrap", type=whole(10, 1_000_000), default=2000, help="bootstrap resamples")
        parser.add_argument("--label", default="", help='what the data are, e.g. "synthetic corpus demo-2012"; '
                            'a label containing "synthetic" marks the report synthetic')
        parser.add_argument("--synthetic", action="store_true", help="mark the report as synthetic data")
        parser.add_argument("--tie-rule", choices=TIE_RULES, default="exclude")
        parser.add_argument("--drop-duplicates", action="store_true",
                            help="drop exact duplicate rows (reported) instead of refusing the file")
        defaults = ScreeningRules()
        parser.add_argument("--max-attention-failures", type=whole(0, 1_000_000), default=defaults.max_attention_failures)
        parser.add_argument("--max-repeat-failures", type=whole(0, 1_000_000), default=defaults.max_repeat_failures)
        parser.add_argument("--min-score-sd", type=finite(0), default=defaults.min_score_sd)
        parser.add_argument("--min-ratings-for-sd", type=whole(0, 1_000_000), default=defaults.min_ratings_for_sd,
                            help="straight-lining applies only to raters with at least this many ratings")
        parser.add_argument("--min-median-rt-ms", type=finite(0), default=defaults.min_median_rt_ms)
        parser.add_argument("--max-playback-failure-rate", type=finite(0, 1), default=defaults.max_playback_failure_rate)

    def handle(self, *args, **opts):
        label, synthetic = opts["label"], True if opts["synthetic"] else None
        if opts["study"]:
            tables, study_label, study_synthetic, design = self.studies(opts["study"])
            ratings, preferences = tables.get("ratings"), tables.get("preferences")
            extra = {k: tables[k] for k in ("mushra", "cmos", "questionnaire") if k in tables}
            label, synthetic = label or study_label, synthetic or study_synthetic or None
        elif not any(opts[k] for k in ("ratings", "preferences", "mushra", "cmos")):
            raise CommandError("give --ratings FILE.csv, --preferences FILE.csv or both (or --mushra, --cmos, or "
                               "--study SLUG)")
        else:
            ratings, preferences, extra = self.csvs(opts)
            design = read_conditions_file(opts["conditions"]) if opts["conditions"] else {}
            problem = design.pop("design_hash_problem", "")
            if problem:
                self.stdout.write(f"design hash not computed: {problem}")
            if opts["score_range"]:
                low, high = opts["score_range"]
                if low >= high:
                    raise CommandError(f"--score-range {low:g} {high:g}: LOW must be below HIGH")
                design["score_range"] = (low, high)
        rules = ScreeningRules(**{field: opts[field] for field in ScreeningRules.__dataclass_fields__})
        out_folder(opts["out"])
        try:
            html = build_report(ratings, preferences, opts["out"], label=label, seed=opts["seed"],
                                synthetic=synthetic, exclude_screened=opts["exclude_screened"],
                                tie_rule=opts["tie_rule"], rules=rules, n_boot=opts["bootstrap"],
                                drop_duplicates=opts["drop_duplicates"], **extra, **design)
        except (TableError, ValueError) as exc:
            raise CommandError(str(exc)) from None
        self.summary(Path(opts["out"]))
        self.stdout.write(f"wrote {html}")

    def csvs(self, opts):
        """The CSV tables, read as text; validation (with file, line and column) happens in analyze."""
        frames = {}
        for key in ("ratings", "preferences", "mushra", "cmos", "questionnaire"):
            if opts[key]:
                try:
                    frame, lines = read_csv_table(opts[key])
                except TableError as exc:
                    raise CommandError(str(exc)) from None
                frames[key] = frame
                frames[key].attrs["source"], frames[key].attrs["lines"] = str(opts[key]), lines
        extra = {k: frames[k] for k in ("mushra", "cmos", "questionnaire") if k in frames}
        return frames.get("ratings"), frames.get("preferences"), extra

    def summary(self, out):
        """What was computed and what was not (with why), for the primary rater set."""
        results = json.loads((out / "results.json").read_text())
        done = computed(results)
        missing = not_computed(results)
        self.stdout.write(f"computed ({len(done)}): " + ", ".join(f"{t}.{k}" for t, k in done))
        for table, key, reason, rows in missing:
            self.stdout.write(f"not computed: {table}.{key}: {reason} ({rows} rows)")
        for name, why in results.get("not_computed_outputs", {}).items():
            self.stdout.write(f"not written: {name}: {why}")

    def studies(self, slugs):
        from evalsite.analysis.sources import design_kwargs, study_tables
        from evalsite.studies.models import Study

        found = {s.slug: s for s in Study.objects.filter(slug__in=slugs)}
        missing = [slug for slug in slugs if slug not in found]
        if missing:
            raise CommandError(f"no such study: {', '.join(missing)}")
        studies = [found[slug] for slug in slugs]
        try:
            tables, label, synthetic = study_tables(studies)
        except ValueError as exc:
            raise CommandError(str(exc)) from None
        if not any(k != "questionnaire" for k in tables):
            raise CommandError(f"no answers yet in {', '.join(slugs)}")
        from evalsite.studies.export import has_answers

        for study in studies:
            if not has_answers(study):
                # analysed with the others, but it has nothing to add: say so, not just leave it out
                self.stdout.write(f"not computed: study {study.slug}: no answers yet")
        return tables, label, synthetic, design_kwargs(studies)
