"""An episode as a video: every control step rendered (software Vulkan here), captioned with what runs.

The world tells its observers of each control step and of what the pipeline narrates (the forward
skill, each plan step by name, the handoff, the residual policy); this observer renders the step,
draws the caption across the top and streams the frame to an MP4 through imageio's ffmpeg (the
encoder ships in the imageio-ffmpeg wheel). Frames are written as they come, never held; for a strip
(``--strip``: one PNG a report can show, where a video cannot be tracked) the last frame of each
phase is kept, at a third of its size.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from invman.errors import ConfigError
from invman.runtime.atomic import check_writable
from invman.sim.world import World

FPS = 20  # ManiSkill's control rate: the video plays in real time


STRIP_TILES = 6  # phases shown in a strip at most (evenly chosen where an episode has more)


def check_video_path(path: str | Path, suffix: str = ".mp4", option: str = "--video") -> Path:
    """Refuse, before any simulation, an output path that cannot be written or has another suffix."""
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise ConfigError(
            f"{option} {str(path)!r}: it is written as {suffix[1:].upper()}; give a path ending in {suffix}"
        )
    return check_writable(path)


class EpisodeVideo:
    """Observe ``world`` (made with ``render=True``) and write its steps to ``path``; a context manager."""

    def __init__(self, world: World, path: str | Path, strip: str | Path | None = None) -> None:
        import imageio.v2 as imageio

        self.world = world
        self.path = check_video_path(path)
        self.strip = None if strip is None else check_video_path(strip, ".png", "--strip")
        self.phases: list[tuple[str, np.ndarray]] = []  # (caption, its last frame, downscaled)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.partial = self.path.with_name(f".{self.path.stem}.partial.mp4")  # moved onto path when whole
        self.writer = imageio.get_writer(self.partial, fps=FPS, codec="libx264", quality=7, macro_block_size=1)
        self.text = ""
        self.frames = 0
        world.observe(self)

    def caption(self, text: str) -> None:
        self.text = text

    def stepped(self) -> None:
        image = self.world.env.render()
        array = image.detach().cpu().numpy() if hasattr(image, "detach") else np.asarray(image)
        frame = np.asarray(array.reshape(-1, *array.shape[-3:])[0], dtype=np.uint8)
        self.writer.append_data(_captioned(frame, self.text))
        self.frames += 1
        if self.strip is not None:
            small = frame[::3, ::3]
            if self.phases and self.phases[-1][0] == self.text:
                self.phases[-1] = (self.text, small)
            else:
                self.phases.append((self.text, small))

    def __enter__(self) -> EpisodeVideo:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.world.unobserve(self)
        self.writer.close()
        if kind is None:
            self.partial.replace(self.path)
            if self.strip is not None and self.phases:
                write_strip(self.strip, self.phases)
        else:
            self.partial.unlink(missing_ok=True)


def write_strip(path: Path, phases: list[tuple[str, np.ndarray]]) -> None:
    """One row of the phases' last frames, each captioned, as a PNG (written atomically)."""
    from PIL import Image

    from invman.runtime.atomic import write_bytes_via

    if len(phases) > STRIP_TILES:
        keep = np.linspace(0, len(phases) - 1, STRIP_TILES).round().astype(int)
        phases = [phases[i] for i in keep]
    tiles = [_captioned(frame, _short(text, frame.shape[1] // 7)) for text, frame in phases]
    row = np.concatenate([np.pad(t, ((0, 0), (0, 4), (0, 0)), constant_values=255) for t in tiles], axis=1)
    write_bytes_via(path, lambda tmp: Image.fromarray(row).save(tmp, format="PNG", optimize=True))


def _short(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1] + "…"


def _captioned(frame: np.ndarray, text: str) -> np.ndarray:
    """The frame with ``text`` in white on a dark band across its top."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    font: Any = ImageFont.load_default(size=max(12, frame.shape[0] // 32))
    band = max(20, frame.shape[0] // 18)
    draw.rectangle((0, 0, frame.shape[1], band), fill=(20, 20, 20))
    draw.text((8, band // 2), text, fill=(255, 255, 255), font=font, anchor="lm")
    return np.asarray(image)
