"""An episode as a video: every control step rendered (software Vulkan here), captioned with what runs.

The world tells its observers of each control step and of what the pipeline narrates (the forward
skill, each plan step by name, the handoff, the residual policy); this observer renders the step,
draws the caption across the top and streams the frame to an MP4 through imageio's ffmpeg (the
encoder ships in the imageio-ffmpeg wheel). Frames are written as they come, never held.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from invman.atomic import check_not_an_input, check_writable
from invman.errors import ConfigError
from invman.sim.world import World

FPS = 20  # ManiSkill's control rate: the video plays in real time


def check_video_path(path: str | Path) -> Path:
    """Refuse, before any simulation, a video path that cannot be written or is not an .mp4."""
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise ConfigError(f"--video {str(path)!r}: the video is written as MP4; give a path ending in .mp4")
    check_not_an_input(path, what="--video")
    return check_writable(path)


class EpisodeVideo:
    """Observe ``world`` (made with ``render=True``) and write its steps to ``path``; a context manager."""

    def __init__(self, world: World, path: str | Path) -> None:
        import imageio.v2 as imageio

        self.world = world
        self.path = check_video_path(path)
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
        self.writer.append_data(
            _captioned(np.asarray(array.reshape(-1, *array.shape[-3:])[0], dtype=np.uint8), self.text)
        )
        self.frames += 1

    def __enter__(self) -> EpisodeVideo:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.world.unobserve(self)
        self.writer.close()
        if kind is None:
            self.partial.replace(self.path)
        else:
            self.partial.unlink(missing_ok=True)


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
