"""`Ros2Source` as an async iterator: the items the transport queues, in order, until the source
is stopped or closed; the end logs the summary and closes the node (no network: a stand-in node)."""

from __future__ import annotations

import asyncio
import logging
from typing import Any

import pytest

from protocol import Mode
from teleop_server.errors import Ros2Error
from teleop_server.sources.ros2.source import Item, Ros2Source
from teleop_server.sources.spec import SourceSpec, parse_source


class _Subscription:
    key = "0/position_controller/commands/std_msgs::msg::dds_::Float64MultiArray_/RIHS01_x"


class _Node:
    def __init__(self) -> None:
        self.closed = 0

    def subscription(self, *_args: Any) -> _Subscription:
        return _Subscription()

    def close(self) -> None:
        self.closed += 1


def _source() -> tuple[Ros2Source, _Node]:
    source = Ros2Source(parse_source("ros2:/position_controller/commands"), domain_id=0)
    node = _Node()
    source._node = node  # opened: `open` keeps it
    return source, node


COMMAND = (Mode.JOINTS, (0.1, 0.2, 0.3, 0.4, 0.5, 0.6))


def test_items_in_order_until_stopped(caplog: pytest.LogCaptureFixture) -> None:
    source, node = _source()

    async def run() -> list[Item]:
        got: list[Item] = []
        async for item in source:
            got.append(item)
            if len(got) == 1:
                source._offer(COMMAND)
                source.stop()
            if len(got) > 2:
                break
        return got

    async def main() -> list[Item]:
        task = asyncio.ensure_future(run())
        await asyncio.sleep(0)
        source._offer(COMMAND)
        return await asyncio.wait_for(task, 5.0)

    with caplog.at_level(logging.INFO):
        assert asyncio.run(main()) == [COMMAND, COMMAND]
    assert node.closed == 1
    assert "ros2:/position_controller/commands: 0 messages received" in caplog.text


def test_closing_ends_an_iteration_that_waits() -> None:
    source, node = _source()

    async def main() -> list[Item]:
        async def run() -> list[Item]:
            return [item async for item in source]

        task = asyncio.ensure_future(run())
        await asyncio.sleep(0)
        source.close()
        return await asyncio.wait_for(task, 5.0)

    assert asyncio.run(main()) == []
    assert node.closed == 1


def test_a_cancelled_consumer_closes_the_source() -> None:
    source, node = _source()

    async def main() -> None:
        async def run() -> None:
            async for _ in source:
                pass

        task = asyncio.ensure_future(run())
        await asyncio.sleep(0)
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task

    asyncio.run(main())
    assert node.closed == 1


def test_a_spec_of_another_kind_is_refused() -> None:
    with pytest.raises(Ros2Error, match="not a ROS 2 topic"):
        Ros2Source(SourceSpec(kind="synthetic"), domain_id=0)
