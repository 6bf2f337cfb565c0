# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The physics in a second process, the stages in this one: a simulation on two CPUs.

On one CPU a frame costs the physics (two MuJoCo steps, the controller, the sensors) plus
the stages; on two they overlap. A forked process runs :class:`SimulationRun` with a consumer
that only encodes each frame (:class:`~balance_monitor.sim.messages.FrameEncoder`) and sends
it here in batches; here the offline consumer feeds the stages
(:meth:`~balance_monitor.sim.offline.PipelineConsumer.on_encoded`). A ``track_target`` scene
needs the stages' answers back: the answer to frame k is followed from frame k +
:data:`~balance_monitor.sim.run.TARGET_LAG_FRAMES` on, as in one process, so the process
waits for it only when the stages are that far behind, and the run is the same either way.
"""

from collections import deque
from dataclasses import replace
import multiprocessing
import time
import traceback
from typing import Optional

from balance_monitor.nodes.stop_signals import (start_with_stop_signals_blocked,
                                                take_stop_signals_in_child)
from balance_monitor.sim.messages import EncodedFrame, FrameEncoder
from balance_monitor.sim.run import (AFTER_FALL_S, RunResult, SimulationRun, StartInfo,
                                     TARGET_LAG_FRAMES)
from balance_monitor.sim.scene import Scene, SceneError
from balance_monitor.sim.simulation import Fall, SensorFrame
from msg_conversions.common import Stamp
import numpy as np

# Frames sent together: fewer, larger sends cost both processes less.
BATCH_SIZE = 32


class _Forwarder:
    """The consumer in the physics process: frames encoded and sent, answers taken back."""

    def __init__(self, connection, encoder: FrameEncoder, answered: bool, lag_frames: int):
        self.connection = connection
        self.encoder = encoder
        self.answered = answered
        self.lag_frames = lag_frames
        self.batch = []
        self.frames = 0
        # Answers received and not yet followed; how many were received in all.
        self.answers = deque()
        self.received = 0
        self.layout = ()

    def flush(self) -> None:
        if self.batch:
            self.connection.send(self.batch)
            self.batch = []

    def start(self, info: StartInfo) -> None:
        self.batch.append(('start', info))

    def on_frame(self, frame: SensorFrame, commanded_com_m: np.ndarray) -> Optional[np.ndarray]:
        """Send the frame; return the answer to the frame ``lag_frames`` before, if due."""
        encoded = self.encoder.encode(frame, commanded_com_m)
        # Sent as plain tuples, the topics and types once: unpickling a frame's dataclasses
        # and arrays cost the stages' process more than some of the stages.
        layout = tuple((topic, msgtype) for topic, msgtype, _ in encoded.messages)
        if layout != self.layout:
            self.layout = layout
            self.batch.append(('layout', layout))
        self.batch.append(('frame', (encoded.time_ns,
                                     tuple(data for _, _, data in encoded.messages),
                                     tuple(encoded.commanded_com_m.tolist()))))
        self.frames += 1
        due = self.frames - self.lag_frames   # the frame (1-based) whose answer is followed
        if not self.answered or due <= 0:
            if len(self.batch) >= BATCH_SIZE:
                self.flush()
            return None
        if self.received < due:
            self.flush()   # the frame whose answer is awaited may still be here
            while self.received < due:
                answers = self.connection.recv()
                self.answers.extend(answers)
                self.received += len(answers)
        elif len(self.batch) >= max(1, self.lag_frames // 2):
            # Half the lag at a time: the stages work on one half while this computes the next.
            self.flush()
        return self.answers.popleft()

    def on_fall(self, fall: Fall) -> None:
        self.batch.append(('fall', fall))

    def close(self) -> None:
        self.flush()


def _simulate(connection, other_end, scene: Scene, encoder: FrameEncoder,
              duration_s: Optional[float], realtime: bool, after_fall_s: float) -> None:
    """Run the physics, sending batches of (kind, payload); ('result', RunResult) last."""
    other_end.close()
    take_stop_signals_in_child()
    try:
        forwarder = _Forwarder(connection, encoder, scene.track_target, TARGET_LAG_FRAMES)
        result = SimulationRun(scene, forwarder, duration_s, realtime, after_fall_s,
                               target_lag_frames=0).run()
        connection.send([('result', result)])
    except (BrokenPipeError, ConnectionResetError, EOFError):   # the parent is gone
        pass
    except SceneError as error:
        connection.send([('error', (SceneError, str(error)))])
    except Exception:   # a defect: raised in the parent with where it happened
        connection.send([('error', (RuntimeError, 'the physics process failed:\n'
                                    + traceback.format_exc()))])
    finally:
        connection.close()


def run_forked(scene: Scene, consumer, duration_s: Optional[float] = None,
               realtime: bool = False, after_fall_s: float = AFTER_FALL_S) -> RunResult:
    """
    Run a scene, the physics in a forked process and ``consumer`` here; return the truth.

    :param consumer: the offline consumer (its ``encoder`` and ``on_encoded`` are used).
    :raises SceneError: as :meth:`SimulationRun.run`.
    """
    if duration_s is not None and not 0.0 < duration_s < float('inf'):
        raise SceneError(f'--duration: expected a time > 0 [s], got {duration_s}')
    context = multiprocessing.get_context('fork')
    here, there = context.Pipe(duplex=True)
    process = context.Process(target=_simulate, daemon=True, args=(
        there, here, scene, consumer.encoder, duration_s, realtime, after_fall_s))
    start_with_stop_signals_blocked(process)
    there.close()
    answered = scene.track_target
    layout = ()
    consumer_s = waiting_s = 0.0
    clock = time.perf_counter
    started = None
    cpu_started = time.process_time()
    try:
        while True:
            before = clock()
            try:
                batch = here.recv()
            except EOFError:
                process.join()
                raise RuntimeError('the physics process ended without a word (exit code '
                                   f'{process.exitcode})') from None
            received = clock()
            waiting_s += received - before
            answers = []
            for kind, payload in batch:
                if kind == 'frame':
                    time_ns, datas, commanded = payload
                    answers.append(consumer.on_encoded(EncodedFrame(
                        time_ns, Stamp(time_ns // 10**9, time_ns % 10**9),
                        [(topic, msgtype, data) for (topic, msgtype), data
                         in zip(layout, datas)], np.array(commanded))))
                elif kind == 'layout':
                    layout = payload
                elif kind == 'start':
                    started = clock()
                    cpu_started = time.process_time()
                    waiting_s = 0.0
                    consumer.start(payload)
                elif kind == 'fall':
                    consumer.on_fall(payload)
                elif kind == 'result':
                    wall_s = clock() - (started if started is not None else before)
                    timings = dict(payload.timings_s)
                    timings['sending'] = timings.pop('consumer')
                    # Each process's CPU time: on an idle machine the run takes the larger.
                    timings['cpu_physics_process'] = timings.pop('cpu')
                    timings.update(consumer=consumer_s + clock() - received,
                                   waiting=waiting_s,
                                   cpu_consumer_process=time.process_time() - cpu_started)
                    return replace(payload, wall_s=wall_s, timings_s=timings)
                else:
                    error, text = payload
                    raise error(text)
            if answered and answers:
                try:
                    here.send(answers)
                except BrokenPipeError:   # it ended (its result is next) or failed (EOF next)
                    answered = False
            consumer_s += clock() - received
    finally:
        consumer.close()
        here.close()
        if process.is_alive():
            process.terminate()
        process.join()
