"""MP4 (H.264, yuv420p) through imageio-ffmpeg's bundled ffmpeg, streamed and atomic.

Frames go one by one down a pipe to ffmpeg (the command ``imageio_ffmpeg.write_frames``
builds), never all in memory.  The video is written to a temporary file next to the
destination and renamed over it on :meth:`VideoWriter.close`; on an error the temporary file
is removed, and a later success removes the temp files a killed run left
(:func:`povsky.atomic.remove_stale_temps`).  ffmpeg's own messages are kept (a temporary file,
not the terminal) and the last of them are part of povsky's one error, so no raw ffmpeg line
precedes it.  yuv420p needs even sizes: an odd width or height is padded by repeating the last
column/row (``size_note`` says so).
"""

from __future__ import annotations

import contextlib
import os
import queue
import subprocess
import tempfile
import threading
from fractions import Fraction
from pathlib import Path

import numpy as np

from povsky.atomic import disk_full, full_disk_error
from povsky.errors import ParameterError, PovskyError
from povsky.images import atomic_output

__all__ = ["VideoWriter", "even_size", "DEFAULT_PRESET", "FPS_RANGE"]

#: x264 preset: "ultrafast" keeps the encoder from needing more CPU than the compositor, at
#: the same PSNR and somewhat larger files
#: (measured: docs/results.md, "Measurements behind design choices").
DEFAULT_PRESET = "ultrafast"
#: Frames per second a video may have (``--fps``): one frame per 10 s up to 240 frames/s
#: (ffmpeg writes an empty or broken file far outside, e.g. at 1e6 or 1e-300).
FPS_RANGE = (0.1, 240.0)


def even_size(width: int, height: int) -> tuple[int, int]:
    """The next even width and height (yuv420p subsamples chroma 2x2)."""
    return width + (width & 1), height + (height & 1)


class VideoWriter:
    """Stream uint8 RGB frames ``(H, W, 3)`` into an H.264 MP4.

    Use as a context manager; ``write(frame)`` per frame.  ``preset``/``crf`` go to x264,
    ``threads`` to ffmpeg (None: ffmpeg's default).  With ``background`` (default) frames are
    copied into a small ring of ``queue_frames`` buffers and piped to ffmpeg by a thread, so
    the caller computes the next frame while the pipe write waits for the encoder.
    """

    def __init__(self, path: str | os.PathLike, width: int, height: int, fps: float = 24.0,
                 *, preset: str = DEFAULT_PRESET, crf: int = 20, threads: int | None = None,
                 background: bool = True, queue_frames: int = 4) -> None:
        low, high = FPS_RANGE
        if not (low <= float(fps) <= high):
            raise ParameterError("fps", f"frames per second must be from {low:g} to {high:g}, "
                              f"got {fps}")
        if not str(path).lower().endswith(".mp4"):
            raise PovskyError(f"{path}: the video output must end in .mp4")
        self.path = Path(path)
        self.width, self.height = int(width), int(height)
        self.out_width, self.out_height = even_size(self.width, self.height)
        self.fps = float(fps)
        self.preset, self.crf, self.threads = preset, int(crf), threads
        self.frames = 0
        self._gen: subprocess.Popen | None = None  # the running ffmpeg
        self._log = None  # ffmpeg's stderr (a temporary file)
        self._cm = None
        self._tmp: Path | None = None
        self._pad: np.ndarray | None = None
        self.background = bool(background)
        self.queue_frames = max(1, int(queue_frames))
        self._thread: threading.Thread | None = None
        self._todo: queue.Queue | None = None
        self._free: queue.Queue | None = None
        self._error: BaseException | None = None

    @property
    def size_note(self) -> str | None:
        if (self.out_width, self.out_height) == (self.width, self.height):
            return None
        return (f"{self.width}x{self.height} is odd; padded to {self.out_width}x"
                f"{self.out_height} for H.264 yuv420p (which needs even sizes)")

    def _command(self) -> list[str]:
        """ffmpeg's command line (as ``imageio_ffmpeg.write_frames`` builds it)."""
        import imageio_ffmpeg

        fps = str(Fraction(self.fps).limit_denominator())
        cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-f", "rawvideo", "-vcodec", "rawvideo",
               "-s", f"{self.out_width}x{self.out_height}", "-pix_fmt", "rgb24", "-r", fps,
               "-i", "-", "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p",
               "-v", "error", "-preset", self.preset, "-crf", str(self.crf),
               "-movflags", "+faststart"]
        if self.threads:
            cmd += ["-threads", str(int(self.threads))]
        return [*cmd, str(self._tmp)]

    def _ffmpeg_says(self) -> str:
        """The last lines ffmpeg wrote to its stderr (its own words), or ''."""
        if self._log is None:
            return ""
        with contextlib.suppress(OSError, ValueError):
            self._log.flush()
            self._log.seek(0)
            text = self._log.read()[-4000:].decode("utf-8", "replace")
            lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
            return "; ".join(lines[-3:])
        return ""

    def _message(self, what: str, exc: BaseException | None = None) -> PovskyError:
        """The one error for a failed encode: a full disk says so; else ffmpeg's words."""
        if self._tmp is not None and disk_full(self._tmp):
            return full_disk_error(self.path, "ffmpeg could not write the video")
        said = self._ffmpeg_says()
        if not said and exc is not None:
            said = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        return PovskyError(f"ffmpeg failed {what} {self.path}" + (f": {said}" if said else ""))

    def open(self) -> VideoWriter:
        self._cm = atomic_output(self.path, clean_stale=True)
        self._tmp = self._cm.__enter__()
        try:
            self._log = tempfile.TemporaryFile(prefix="povsky-ffmpeg-")  # noqa: SIM115
            self._gen = subprocess.Popen(self._command(), stdin=subprocess.PIPE,
                                         stdout=subprocess.DEVNULL, stderr=self._log,
                                         start_new_session=True)  # Ctrl-C is povsky's
        except Exception as exc:
            error = self._message("to start for", exc)
            self._fail(exc)
            raise error from None
        shape = (self.out_height, self.out_width, 3)
        if self.background:
            self._todo = queue.Queue()
            self._free = queue.Queue()
            for _ in range(self.queue_frames + 1):
                self._free.put(np.empty(shape, dtype=np.uint8))
            self._thread = threading.Thread(target=self._pump, name="povsky-ffmpeg-pipe",
                                            daemon=True)
            self._thread.start()
        elif (self.out_width, self.out_height) != (self.width, self.height):
            self._pad = np.empty(shape, dtype=np.uint8)
        return self

    def _pump(self) -> None:
        """Writer thread: send queued buffers down the pipe (the write releases the GIL)."""
        assert self._todo is not None and self._free is not None
        while True:
            buf = self._todo.get()
            if buf is None:
                return
            if self._error is None:
                try:
                    self._send(buf)
                except BaseException as exc:  # reported by the next write() or close()
                    self._error = exc
            self._free.put(buf)

    def _send(self, frame: np.ndarray) -> None:
        assert self._gen is not None and self._gen.stdin is not None
        self._gen.stdin.write(memoryview(frame).cast("B"))

    def _stop_thread(self) -> None:
        if self._thread is not None:
            self._todo.put(None)
            self._thread.join()
            self._thread = None

    def _copy_in(self, f: np.ndarray, dst: np.ndarray) -> np.ndarray:
        dst[: self.height, : self.width] = f
        if self.out_width != self.width:
            dst[: self.height, -1] = f[:, -1]
        if self.out_height != self.height:
            dst[-1] = dst[-2]
        return dst

    def write(self, frame: np.ndarray) -> None:
        """Send one ``(H, W, 3)`` uint8 frame to the encoder."""
        if self._gen is None:
            raise RuntimeError("VideoWriter is not open")
        f = np.asarray(frame)
        if f.shape != (self.height, self.width, 3) or f.dtype != np.uint8:
            raise ValueError(f"expected ({self.height}, {self.width}, 3) uint8, got "
                             f"{f.shape} {f.dtype}")
        if self._error is not None:
            exc = self._error
            error = self._message("while writing", exc)
            self._fail(exc)
            raise error from None
        if self._thread is not None:
            buf = self._free.get()
            self._todo.put(self._copy_in(f, buf))
            self.frames += 1
            return
        if self._pad is not None:
            f = self._copy_in(f, self._pad)
        elif not f.flags.c_contiguous:
            f = np.ascontiguousarray(f)
        try:
            self._send(f)
        except Exception as exc:
            error = self._message("while writing", exc)
            self._fail(exc)
            raise error from None
        self.frames += 1

    def close(self) -> None:
        """Finish the encode and move the video into place."""
        if self._gen is None:
            return
        self._stop_thread()
        if self._error is not None:
            exc = self._error
            error = self._message("while writing", exc)
            self._fail(exc)
            raise error from None
        proc = self._gen
        try:
            proc.stdin.close()
            rc = proc.wait()
        except Exception as exc:
            error = self._message("finishing", exc)
            self._fail(exc)
            raise error from None
        if self.frames == 0:
            self._fail(PovskyError("no frames"))
            raise PovskyError(f"no frames were written to {self.path}")
        size = self._tmp.stat().st_size if self._tmp is not None and self._tmp.exists() else 0
        if rc or size == 0:
            error = self._message(f"(exit status {rc}) writing")
            self._fail(PovskyError("ffmpeg failed"))
            raise error
        self._gen = None
        self._close_log()
        cm, self._cm = self._cm, None
        cm.__exit__(None, None, None)

    def _close_log(self) -> None:
        log, self._log = self._log, None
        if log is not None:
            with contextlib.suppress(OSError):
                log.close()

    def abort(self) -> None:
        """Stop ffmpeg and remove the temporary file (the destination is left alone)."""
        self._fail(RuntimeError("aborted"))

    def _fail(self, exc: BaseException) -> None:
        self._error = self._error or exc
        self._stop_thread()
        proc, self._gen = self._gen, None
        if proc is not None:  # already failing; ffmpeg's complaint is in the error
            with contextlib.suppress(Exception):
                proc.stdin.close()
            with contextlib.suppress(Exception):
                proc.kill()
            with contextlib.suppress(Exception):
                proc.wait()
        self._close_log()
        cm, self._cm = self._cm, None
        if cm is not None:
            try:
                cm.__exit__(type(exc), exc, exc.__traceback__)
            except BaseException as again:  # atomic_output re-raises the exception it gets
                if again is not exc:
                    raise

    def __enter__(self) -> VideoWriter:
        return self.open()

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self._fail(exc if exc is not None else RuntimeError("error"))
