"""H.264 video through imageio-ffmpeg: frames are streamed in as they are made.

yuv420p needs even dimensions; the size is checked instead of letting ffmpeg resize silently
(``macro_block_size=2``). The file is written under a temporary name, checked (frame count and
size) and renamed when complete.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow",
                "slower", "veryslow")


class VideoError(RuntimeError):
    pass


def _ffmpeg():
    try:
        import imageio_ffmpeg
    except ImportError as exc:
        raise VideoError(f"imageio-ffmpeg is not installed ({exc}); run `make install`") from None
    return imageio_ffmpeg


class VideoWriter:
    def __init__(self, path: Path, width: int, height: int, fps: float, crf: int = 20,
                 preset: str = "veryfast"):
        if width % 2 or height % 2:
            raise VideoError(f"video size {width}x{height} is odd; expected even width and "
                             "height (H.264 yuv420p)")
        self.path = Path(path)
        self.size = (width, height)
        self.fps = fps
        self.count = 0
        self.tmp = self.path.with_name(f".{self.path.stem}.tmp-{os.getpid()}.mp4")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._gen = _ffmpeg().write_frames(
            str(self.tmp), self.size, fps=fps, codec="libx264", pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p", quality=None, macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=["-preset", preset, "-crf", str(crf), "-movflags", "+faststart"])
        self._gen.send(None)

    def write(self, frame: np.ndarray) -> None:
        if frame.shape != (self.size[1], self.size[0], 3) or frame.dtype != np.uint8:
            raise VideoError(f"frame of shape {frame.shape} {frame.dtype}; expected "
                             f"({self.size[1]}, {self.size[0]}, 3) uint8")
        self._gen.send(np.ascontiguousarray(frame))
        self.count += 1

    def close(self) -> dict:
        """Finish the file, check it, give it its final name. Returns what was checked."""
        self._gen.close()
        info = probe_video(self.tmp)
        if info["frames"] != self.count or (info["width"], info["height"]) != self.size:
            self.tmp.unlink(missing_ok=True)
            raise VideoError(f"video check failed: wrote {self.count} frames of "
                             f"{self.size[0]}x{self.size[1]}, the file has {info['frames']} of "
                             f"{info['width']}x{info['height']}")
        os.replace(self.tmp, self.path)
        return info

    def abort(self) -> None:
        try:
            self._gen.close()
        except Exception:
            pass
        self.tmp.unlink(missing_ok=True)


def probe_video(path: Path) -> dict:
    """Frame count, size and frame rate of a video file, as ffmpeg reads it."""
    ff = _ffmpeg()
    reader = ff.read_frames(str(path))
    meta = reader.__next__()
    reader.close()
    frames, _ = ff.count_frames_and_secs(str(path))
    width, height = meta["size"]
    return {"frames": int(frames), "width": int(width), "height": int(height),
            "fps": float(meta["fps"]), "codec": meta.get("codec")}
