"""The data folder's real takes as motion JSON, the last few kept (retargeting one takes ~0.1 s)."""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

from gesticulate.formats.motion_json import motion_to_json
from gesticulate.importers.catalog import Take


class MotionCache:
    """The last ``size`` sample motions as JSON documents."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._items: OrderedDict[str, dict[str, Any]] = OrderedDict()

    def get(self, take: Take) -> dict[str, Any]:
        if take.id in self._items:
            self._items.move_to_end(take.id)
            return self._items[take.id]
        doc = motion_to_json(take.load())
        doc["meta"].update({"id": take.id, "source": take.source, "style": take.style})
        self._items[take.id] = doc
        if len(self._items) > self._size:
            self._items.popitem(last=False)
        return doc
