"""Offscreen rendering through pyrender/EGL: frames are pictures of the head, in the right place."""
import numpy as np
import pytest

from synthesis.render import render_frames
from synthesis.render.scene import BACKGROUND, check_size

SIZE = (160, 120)


def frame(**values):
    f = np.zeros(68)
    for key, value in values.items():
        f[int(key[1:]) - 1] = value
    return f


@pytest.fixture(scope="module")
def frames():
    poses = [frame(), frame(f49=0.35 / 1e-5), frame(f19=1024, f20=1024)]
    return list(render_frames(np.stack(poses), SIZE))


def test_a_frame_is_an_image_of_the_head_not_a_blank(frames):
    img = frames[0]
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    background = np.round(np.array(BACKGROUND) * 255)
    head = np.abs(img.astype(float) - background).sum(-1) > 30
    assert 0.2 < head.mean() < 0.8                 # the head fills a good part of the frame, not all
    assert img[head].std() > 10                    # and is shaded, not a flat silhouette
    assert (np.abs(img[0, 0].astype(float) - background) <= 2).all()   # corners show the background
    cols = np.nonzero(head.any(0))[0]
    assert abs((cols.min() + cols.max()) / 2 - 80) < 8   # centred horizontally


def test_turning_the_head_changes_only_the_head_region_and_moves_the_face_to_her_left(frames):
    a, b = frames[0].astype(int), frames[1].astype(int)
    changed = np.abs(a - b).sum(-1) > 20
    assert changed.mean() > 0.02
    rows, cols = np.nonzero(changed)
    assert not changed[-5:].any()                 # the shoulders (bottom of the frame) stay
    assert (cols > 30).all() and (cols < 130).all()
    # her left is the viewer's right: the eyes move right
    assert sclera(b)[1].mean() > sclera(a)[1].mean() + 3


def sclera(img):
    """(rows, cols) of the whites of the eyes: bright, unsaturated pixels."""
    img = img.astype(int)
    return np.nonzero((img.min(-1) > 150) & (img.max(-1) - img.min(-1) < 40))


def test_closing_the_eyelids_hides_the_whites_of_the_eyes(frames):
    rows, cols = sclera(frames[0])
    assert len(rows) > 6 and (cols < 80).any() and (cols > 80).any()   # both eyes
    assert len(sclera(frames[2])[0]) == 0


@pytest.mark.parametrize("size", [(161, 120), (160, 0), (-2, 4)])
def test_sizes_must_be_positive_and_even(size):
    with pytest.raises(ValueError, match="even"):
        check_size(size)


def test_without_antialiasing_the_same_picture_with_hard_edges():
    pose = np.zeros((1, 68))
    smooth = next(render_frames(pose, SIZE)).astype(int)
    hard = next(render_frames(pose, SIZE, antialias=False)).astype(int)
    again = next(render_frames(pose, SIZE)).astype(int)
    np.testing.assert_array_equal(again, smooth)          # switching back restores 4x multisampling
    diff = np.abs(smooth - hard).sum(-1)
    assert 0 < (diff > 0).mean() < 0.2                    # only edge pixels differ
    assert np.abs(smooth - hard).mean() < 2
