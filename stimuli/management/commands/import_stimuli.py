"""python manage.py import_stimuli MANIFEST --set NAME: register one's own media files (see stimuli.importer)."""
from django.core.management.base import BaseCommand, CommandError

from stimuli.importer import ImportError_, import_stimuli
from stimuli.manifest import ManifestError
from stimuli.register import RegistrationError


class Command(BaseCommand):
    help = ("Import the audio or video files a manifest (CSV or JSON with file, condition, item and any other "
            "columns) lists into a stimulus set: probed, stripped of metadata, stored under opaque ids and padded "
            "to one size per item. Safe to interrupt and to run again.")

    def add_arguments(self, parser):
        parser.add_argument("manifest", help="CSV or JSON manifest; relative file paths resolve against its folder")
        parser.add_argument("--set", dest="set_name", required=True, help="name of the stimulus set (a slug)")
        parser.add_argument("--transcode", action="store_true",
                            help="re-encode files browsers do not play (video to H.264/AAC MP4, audio to PCM "
                                 "WAV), and items that mix formats to one")
        parser.add_argument("--keep-audio-format", action="store_true",
                            help="store compressed audio (FLAC, MP3, Ogg, M4A, WebM) as it is instead of as PCM "
                                 "WAV; its padding then lets a rater read each file's encoded size")

    def handle(self, *args, **opts):
        name = opts["set_name"]
        verbose = opts["verbosity"] > 1
        try:
            result = import_stimuli(opts["manifest"], name, transcode=opts["transcode"],
                                    keep_audio_format=opts["keep_audio_format"],
                                    progress=self.stdout.write if verbose else None)
        except (ManifestError, ImportError_, RegistrationError) as error:
            raise CommandError(str(error)) from None
        if result.stimulus_set is None:
            self.stdout.write(f"stimulus set {name}: nothing imported, {len(result.failed)} failed; the set was "
                              "not created")
        else:
            total = result.stimulus_set.stimuli.count()
            items = result.stimulus_set.stimuli.values("item").distinct().count()
            self.stdout.write(
                f"stimulus set {name}: {len(result.imported)} imported, {len(result.kept)} kept "
                f"({len(result.updated)} with new attributes), {len(result.failed)} failed; {total} stimuli in "
                f"{items} items; manifest {result.manifest}"
            )
        if result.failed:
            raise CommandError(f"{len(result.failed)} file(s) not imported (fix them and run again; the others "
                               "are kept):\n  " + "\n  ".join(result.failed))
