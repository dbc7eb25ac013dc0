"""Drive simulated raters through a study's real pages and answer endpoint."""
import json

from django.core.management.base import BaseCommand, CommandError

from evalsite.lib import finite, whole

from ...models import Study
from ...simulate import FIG8_MEANS, FIG9_PREFERENCES, EffectModel, parse_pairs, simulate


class Command(BaseCommand):
    help = ("Run N simulated raters through a study, in-process or against --base-url, with an effect model "
            "(per-condition mean scores, pair preference probabilities, rater and trial noise), seeded.")

    def add_arguments(self, parser):
        parser.add_argument("study", help="study slug")
        parser.add_argument("--raters", type=whole(1, 100_000), default=20)
        parser.add_argument("--seed", type=whole(0, 2**63 - 1), default=0)
        parser.add_argument("--first", type=whole(0, 100_000), default=0, help="index of the first simulated rater")
        parser.add_argument("--base-url", help="a running server (default: in-process test client)")
        parser.add_argument("--workers", type=whole(1, 64), default=1, help="raters run concurrently (threads)")
        parser.add_argument("--means", default="", help=f"COND=MEAN,... over the defaults {FIG8_MEANS}")
        parser.add_argument("--preferences", default="", help=f"A-B=P(A),... over the defaults {FIG9_PREFERENCES}")
        parser.add_argument("--rater-sd", type=finite(0, 100), default=0.4)
        parser.add_argument("--noise-sd", type=finite(0, 100), default=0.7)
        parser.add_argument("--no-preference", type=finite(0, 1), default=0.0)
        parser.add_argument("--lapse", type=finite(0, 1), default=0.0, help="chance of ignoring an instructed check")
        parser.add_argument("--playback-failure", type=finite(0, 1), default=0.0)

    def handle(self, *args, **o):
        study = Study.objects.filter(slug=o["study"]).first()
        if study is None:
            raise CommandError(f"no study {o['study']!r}")
        try:
            effect = EffectModel(
                means={**FIG8_MEANS, **parse_pairs(o["means"])},
                preferences={**FIG9_PREFERENCES, **parse_pairs(o["preferences"])},
                rater_sd=o["rater_sd"], noise_sd=o["noise_sd"], no_preference=o["no_preference"],
                lapse=o["lapse"], playback_failure=o["playback_failure"],
            )
        except ValueError as error:
            raise CommandError(f"--means/--preferences: {error}") from None
        runs = simulate(study, o["raters"], effect, o["seed"], o["base_url"], o["workers"], o["first"])
        states = {}
        for run in runs:
            states[run.state] = states.get(run.state, 0) + 1
        summary = {"study": study.slug, "raters": len(runs), "states": states,
                   "answers": sum(len(r.answers) for r in runs), "errors": sum(len(r.errors) for r in runs),
                   "seed": o["seed"]}
        self.stdout.write(json.dumps(summary))
