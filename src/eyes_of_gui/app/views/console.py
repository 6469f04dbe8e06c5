"""The message console: every message in and out, and the link's events, one line each.

GUI thread. Like cfclient's console tab or Serial Studio's terminal: time, direction, seq, type
and decoded fields (``message_text``); a filter by message type, a search (text or regular
expression), Pause, Copy (the selected lines, or all), Save, Clear. The lines come from a
``ConsoleSource`` (the session's message log, which keeps the streams apart from commands,
answers and events, and those longer) when the display timer calls ``tick``: at most
``PERIOD_S`` apart and only while the console is in sight, so a closed console costs nothing
and an open one appends a batch at a time however fast the device streams; it follows the
newest line unless the view was scrolled back. Its rows are bounded as the log is; a line's
text is made only when it is shown or copied, and only its part in sight is drawn.
"""

from __future__ import annotations

import heapq
import re
import time
from collections import deque
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, Protocol

from PySide6.QtCore import (
    QAbstractListModel,
    QModelIndex,
    QPersistentModelIndex,
    QPointF,
    Qt,
    Signal,
)
from PySide6.QtGui import (
    QAction,
    QColor,
    QFontDatabase,
    QGuiApplication,
    QKeySequence,
    QPainter,
    QPalette,
)
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QFileDialog,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QMenu,
    QStyle,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QTableView,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from eyes_of_gui.app.model.message_text import (
    BAD_TYPE,
    EVENT,
    KIND,
    T_S,
    TX,
    TYPE,
    LogEntry,
    Parsed,
    line,
    parse,
    type_names,
)
from eyes_of_gui.app.model.snapshot import DisplaySnapshot
from eyes_of_gui.app.theme import STATE_COLOURS, state_style
from eyes_of_gui.app.views.button_bar import button_bar

LINE_CHARS = 320
"""The lines' column is this many characters wide (a frame's or attitude's line is about 250),
scrolled sideways; wider lines are cut short on screen, never when copied."""
TEXT_MARGIN_PX = 3
PERIOD_S = 0.25
"""New lines are taken at most 4 times a second, a batch each time: every batch repaints the
rows in sight, and at 10 a second that alone cost 3 % of a core at the paper's rate
(docs/benchmarks.md)."""
STREAM_TYPES = frozenset({"STEREO_FRAME", "FLOW", "ATTITUDE", "STATUS"})
"""What the device streams by itself; "Hide streams" leaves commands, answers and events."""
ModelIndex = QModelIndex | QPersistentModelIndex


class ConsoleSource(Protocol):
    """Where the lines come from (``session.message_log.MessageLog``)."""

    capacity: int
    stream_capacity: int
    other_capacity: int

    @property
    def oldest(self) -> int: ...

    def since(self, position: int) -> tuple[list[LogEntry], int, int]: ...

    def clear(self) -> None: ...


class ConsoleModel(QAbstractListModel):
    """The lines shown: the last ``capacity`` entries whose type passes the filter."""

    def __init__(self, capacity: int, parent: Any = None) -> None:
        super().__init__(parent)
        self.capacity = capacity
        self._rows: list[Parsed] = []
        self._text: dict[int, str] = {}
        """Lines already worded, by id of their entry."""
        self._colours = {TX: QColor(STATE_COLOURS["replay"]), EVENT: QColor(STATE_COLOURS["warn"]),
                         BAD_TYPE: QColor(STATE_COLOURS["error"])}

    def rowCount(self, parent: ModelIndex = QModelIndex()) -> int:  # noqa: N802, B008 (Qt)
        return 0 if parent.isValid() else len(self._rows)

    def data(self, index: ModelIndex, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if not index.isValid() or index.row() >= len(self._rows):
            return None
        parsed = self._rows[index.row()]
        if role == Qt.ItemDataRole.DisplayRole:
            return self.text(parsed)
        if role == Qt.ItemDataRole.ForegroundRole:
            return self.colour(index.row())
        return None

    def text(self, parsed: Parsed) -> str:
        key = id(parsed)
        text = self._text.get(key)
        if text is None:
            text = self._text[key] = line(parsed)
        return text

    def row_text(self, row: int) -> str:
        return self.text(self._rows[row])

    def colour(self, row: int) -> QColor | None:
        parsed = self._rows[row]
        return self._colours.get(BAD_TYPE if parsed[TYPE] == BAD_TYPE else parsed[KIND])

    def lines(self, rows: Iterable[int] | None = None) -> list[str]:
        chosen = range(len(self._rows)) if rows is None else rows
        return [self.text(self._rows[row]) for row in chosen]

    def type_of(self, row: int) -> str:
        return self._rows[row][TYPE]

    def append(self, parsed: list[Parsed]) -> int:
        """Add ``parsed`` at the end, dropping the oldest rows beyond ``capacity``; returns
        how many were dropped."""
        if not parsed:
            return 0
        parsed = parsed[-self.capacity:]
        excess = max(len(self._rows) + len(parsed) - self.capacity, 0)
        if excess:
            self.beginRemoveRows(QModelIndex(), 0, excess - 1)
            for gone in self._rows[:excess]:
                self._text.pop(id(gone), None)
            del self._rows[:excess]
            self.endRemoveRows()
        first = len(self._rows)
        self.beginInsertRows(QModelIndex(), first, first + len(parsed) - 1)
        self._rows.extend(parsed)
        self.endInsertRows()
        return excess

    def reset(self, parsed: list[Parsed]) -> None:
        self.beginResetModel()
        self._rows = list(parsed[-self.capacity:])
        self._text.clear()
        self.endResetModel()


class ConsolePanel(QWidget):
    """Filter, Pause, Copy, Copy all, Clear above the lines (see the module docstring)."""

    lines_added = Signal(int)
    """How many lines a batch added (after the filter)."""
    saved = Signal(str)
    """What became of Save…, for the status bar."""

    def __init__(self, source: ConsoleSource, parent: QWidget | None = None,
                 clock_s: Callable[[], float] = time.monotonic) -> None:
        super().__init__(parent)
        self.setObjectName("consolePanel")
        self.source = source
        self._clock_s = clock_s
        self._position = source.oldest
        self._due_s = 0.0
        self._streams: deque[Parsed] = deque(maxlen=source.stream_capacity)
        self._others: deque[Parsed] = deque(maxlen=source.other_capacity)
        """Every entry taken from the source, opened, streams apart from the rest as the
        source keeps them (the filter picks from these)."""
        self._search: re.Pattern[str] | None = None
        self._shown_types = set(type_names())
        self.model = ConsoleModel(source.capacity, self)

        # Tool buttons: as wide as their words (a push button is 80 px at least), so the
        # console fits beside another panel on a small screen.
        self.types_button = QToolButton(
            objectName="consoleTypesButton", popupMode=QToolButton.ToolButtonPopupMode.InstantPopup,
            toolTip="Which message types the console shows")
        # Its own "▾" in the text: the style's indicator would be drawn over the words.
        self.types_button.setStyleSheet("QToolButton::menu-indicator { image: none; }")
        self.types_button.setFixedWidth(self.types_button.fontMetrics().horizontalAdvance(
            "Types: 00 of 00 ▾") + 16)
        self.types_menu = QMenu(self.types_button)
        self.type_actions: dict[str, QAction] = {}
        self._build_types_menu()
        self.types_button.setMenu(self.types_menu)
        self.pause_button = QToolButton(
            text="Pause", objectName="consolePauseButton", checkable=True,
            toolTip="Freeze the console; messages are still kept (the last "
                    f"{source.capacity}) and shown on Resume")
        self.pause_button.setFixedWidth(self.pause_button.fontMetrics().horizontalAdvance(
            "Resume") + 16)
        self.copy_button = QToolButton(
            text="Copy", objectName="consoleCopyButton",
            toolTip="Copy the selected lines, or every line when none is selected (Ctrl+C)")
        self.copy_all_button = QToolButton(text="Copy all", objectName="consoleCopyAllButton",
                                           toolTip="Copy every line shown")
        self.clear_button = QToolButton(text="Clear", objectName="consoleClearButton",
                                        toolTip="Forget the lines shown and kept")
        self.save_button = QToolButton(text="Save…", objectName="consoleSaveButton",
                                       toolTip="Save the lines shown (filtered) to a text file")
        self.search_edit = QLineEdit(
            objectName="consoleSearchEdit", placeholderText="Search", clearButtonEnabled=True,
            toolTip="Show only the lines with this text (any case); with Regex, a regular "
                    "expression")
        self.search_edit.setMinimumWidth(self.search_edit.fontMetrics().horizontalAdvance(
            "Search lines") + 24)
        self.regex_check = QCheckBox("Regex", objectName="consoleRegexCheck",
                                     toolTip="Search with a regular expression (Python's)")
        self.count_label = QLabel("", objectName="consoleCountLabel")
        # A fixed size: a new count never asks the window for a new layout (which repaints
        # all of it).
        metrics = self.count_label.fontMetrics()
        self.count_label.setFixedSize(metrics.horizontalAdvance(" 00000 lines "),
                                      metrics.lineSpacing() + 2)
        self.count_label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)

        self.view = _line_view(self.model)
        self.view.setContextMenuPolicy(Qt.ContextMenuPolicy.ActionsContextMenu)
        copy_action = QAction("Copy", self.view, shortcut=QKeySequence.StandardKey.Copy,
                              shortcutContext=Qt.ShortcutContext.WidgetShortcut)
        copy_action.triggered.connect(self.copy)
        copy_all_action = QAction("Copy all", self.view)
        copy_all_action.triggered.connect(self.copy_all)
        clear_action = QAction("Clear", self.view)
        clear_action.triggered.connect(self.clear)
        self.view.addActions([copy_action, copy_all_action, clear_action])

        bar = QHBoxLayout()
        bar.setContentsMargins(0, 0, 0, 0)
        bar.addWidget(button_bar(
            "consoleBar", (self.types_button, self.search_edit, self.regex_check),
            (self.pause_button, self.copy_button, self.copy_all_button, self.save_button,
             self.clear_button)), stretch=1)
        bar.addWidget(self.count_label)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.setSpacing(2)
        layout.addLayout(bar)
        layout.addWidget(self.view, stretch=1)

        self.pause_button.toggled.connect(self._on_pause_toggled)
        self.copy_button.clicked.connect(self.copy)
        self.copy_all_button.clicked.connect(self.copy_all)
        self.clear_button.clicked.connect(self.clear)
        self.save_button.clicked.connect(self.ask_save)
        self.search_edit.textChanged.connect(self._on_search_changed)
        self.regex_check.toggled.connect(self._on_search_changed)
        self._show_count()

    # -- the filter ------------------------------------------------------------------------------

    def _build_types_menu(self) -> None:
        menu = self.types_menu
        for text, name, types in (
            ("Show all", "consoleShowAllAction", set(type_names())),
            ("Hide streams (frames, flow, attitude, status)", "consoleHideStreamsAction",
             set(type_names()) - STREAM_TYPES),
            ("Show none", "consoleShowNoneAction", set()),
        ):
            action = menu.addAction(text)
            action.setObjectName(name)
            action.triggered.connect(lambda _=False, chosen=types: self.set_shown_types(chosen))
        menu.addSeparator()
        for name in type_names():
            action = menu.addAction(name)
            action.setObjectName(f"consoleType_{name.replace(' ', '_')}")
            action.setCheckable(True)
            action.setChecked(True)
            action.toggled.connect(lambda on, n=name: self._toggle_type(n, on))
            self.type_actions[name] = action
        self._label_types()

    @property
    def shown_types(self) -> frozenset[str]:
        return frozenset(self._shown_types)

    def set_shown_types(self, types: Iterable[str]) -> None:
        """Show the lines of ``types`` only (names from ``message_text.type_names``)."""
        self._shown_types = set(types) & set(type_names())
        for name, action in self.type_actions.items():
            action.blockSignals(True)
            action.setChecked(name in self._shown_types)
            action.blockSignals(False)
        self._refilter()

    def _toggle_type(self, name: str, on: bool) -> None:
        if on:
            self._shown_types.add(name)
        else:
            self._shown_types.discard(name)
        self._refilter()

    def set_search(self, text: str, *, regex: bool = False) -> None:
        """Show only the lines containing ``text`` (any case), or matching it as a regular
        expression; "" shows every line the type filter lets through."""
        self.regex_check.setChecked(regex)
        self.search_edit.setText(text)
        self._on_search_changed()

    def _on_search_changed(self, *_: object) -> None:
        text = self.search_edit.text()
        pattern = text if self.regex_check.isChecked() else re.escape(text)
        try:
            self._search = re.compile(pattern, re.IGNORECASE) if text else None
        except re.error as exc:
            self._search = None
            self.search_edit.setStyleSheet(state_style("error"))
            self.search_edit.setToolTip(f"Not a regular expression: {exc}")
            return
        self.search_edit.setStyleSheet("")
        self.search_edit.setToolTip("Show only the lines with this text (any case); with "
                                    "Regex, a regular expression")
        self._refilter()

    def _passes(self, parsed: Parsed) -> bool:
        return parsed[TYPE] in self._shown_types and (
            self._search is None or self._search.search(line(parsed)) is not None)

    def _kept(self) -> list[Parsed]:
        """What is kept, streams and the rest, in the order it came."""
        return list(heapq.merge(self._streams, self._others, key=_order))

    def _refilter(self) -> None:
        self._label_types()
        self.model.reset([p for p in self._kept() if self._passes(p)])
        self._show_count()
        self.view.scrollToBottom()

    def _label_types(self) -> None:
        count, every = len(self._shown_types), len(type_names())
        text = "Types: all" if count == every else f"Types: {count} of {every}"
        self.types_button.setText(f"{text} ▾")

    # -- taking lines ----------------------------------------------------------------------------

    @property
    def paused(self) -> bool:
        return self.pause_button.isChecked()

    def show_snapshot(self, _snapshot: DisplaySnapshot) -> None:
        """The display's tick (its panel reads the snapshot): take a batch, when due."""
        self.tick()

    def tick(self, force: bool = False) -> int:
        """Take what the source has new (the display timer calls this on every tick); returns
        the lines added. Nothing is done while the console is paused, hidden or behind another
        tab, or sooner than ``PERIOD_S`` after the last batch (``force``: now, seen or not)."""
        if self.paused:
            return 0
        now_s = self._clock_s()
        if not force and (now_s < self._due_s or not self.on_screen()):
            return 0
        self._due_s = now_s + PERIOD_S
        entries, self._position, missed = self.source.since(self._position)
        if not entries and not missed:
            return 0
        if missed:  # room for the line that says so
            missed += max(len(entries) - self.model.capacity + 1, 0)
            entries = entries[-(self.model.capacity - 1):]
        parsed = [parse(entry) for entry in entries]
        if missed:
            note: LogEntry = (entries[0][T_S] if entries else time.time(), EVENT,
                              f"… {missed} messages not shown (only the last "
                              f"{self.source.stream_capacity} of the streams and "
                              f"{self.source.other_capacity} others are kept)")
            parsed.insert(0, parse(note))
        for item in parsed:
            (self._streams if item[TYPE] in STREAM_TYPES else self._others).append(item)
        shown = [p for p in parsed if self._passes(p)]
        bar = self.view.verticalScrollBar()
        following, at = bar.value() >= bar.maximum(), bar.value()
        dropped = self.model.append(shown)
        if following and shown:
            self.view.scrollToBottom()
        elif dropped:  # the lines being read stay where they are while they are kept
            bar.setValue(max(at - dropped, 0))
        self._show_count()
        self.lines_added.emit(len(shown))
        return len(shown)

    def on_screen(self) -> bool:
        """Shown and not behind another tab (Qt moves a dock of a tab group that is not in
        front out of sight, but leaves it visible)."""
        return self.isVisible() and not self.visibleRegion().isEmpty()

    def _on_pause_toggled(self, paused: bool) -> None:
        self.pause_button.setText("Resume" if paused else "Pause")
        self._show_count()
        if not paused:
            self.tick(force=True)

    def _show_count(self) -> None:
        rows = self.model.rowCount()
        self.count_label.setText(f"{rows} line{'s' if rows != 1 else ''}")

    # -- copy and clear --------------------------------------------------------------------------

    def selected_rows(self) -> list[int]:
        return sorted(index.row() for index in self.view.selectionModel().selectedIndexes())

    def copy(self) -> str:
        """Put the selected lines (every line, with none selected) on the clipboard."""
        rows = self.selected_rows()
        text = "\n".join(self.model.lines(rows or None))
        QGuiApplication.clipboard().setText(text)
        return text

    def copy_all(self) -> str:
        text = "\n".join(self.model.lines())
        QGuiApplication.clipboard().setText(text)
        return text

    def clear(self) -> None:
        """Forget every line, shown and kept; new ones keep coming."""
        self.source.clear()
        self._streams.clear()
        self._others.clear()
        self.model.reset([])
        self._show_count()


    def save(self, path: str | Path) -> bool:
        """Write the lines shown to a UTF-8 text file; says in the count label what became of
        it (and returns whether it was written)."""
        lines = self.model.lines()
        try:
            Path(path).write_text("\n".join(lines) + ("\n" if lines else ""), encoding="utf-8")
        except OSError as exc:
            self.saved.emit(f"Console not saved: {path}: {exc.strerror or exc}")
            return False
        self.saved.emit(f"Saved {len(lines)} console line{'s' if len(lines) != 1 else ''} "
                        f"to {path}")
        return True

    def ask_save(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save the console", "eyes-of-console.txt",
                                              "Text files (*.txt *.log)")
        if path:
            self.save(path)


def _order(parsed: Parsed) -> float:
    return parsed[T_S]


class _LineDelegate(QStyledItemDelegate):
    """Paints the part of a row's line that is in sight: every batch repaints the rows shown,
    and laying out a whole 250-character line costs twice its visible 120 (a monospace font:
    every character is ``advance`` wide)."""

    def __init__(self, model: ConsoleModel, view: QTableView) -> None:
        super().__init__(view)
        self._model = model
        self._view = view
        self.advance = view.fontMetrics().horizontalAdvance("0")
        self._ascent = view.fontMetrics().ascent()

    def paint(self, painter: QPainter, option: QStyleOptionViewItem, index: ModelIndex) -> None:
        rect = option.rect  # type: ignore[attr-defined]
        palette: QPalette = option.palette  # type: ignore[attr-defined]
        row = index.row()
        if option.state & QStyle.StateFlag.State_Selected:  # type: ignore[attr-defined]
            painter.fillRect(rect, palette.highlight())
            colour = palette.color(QPalette.ColorRole.HighlightedText)
        else:
            colour = self._model.colour(row) or palette.color(QPalette.ColorRole.Text)
        advance = self.advance
        first = max(0, -(rect.left() + TEXT_MARGIN_PX) // advance)
        count = self._view.viewport().width() // advance + 2
        text = self._model.row_text(row)[first:first + count]
        painter.setPen(colour)
        painter.drawText(QPointF(rect.left() + TEXT_MARGIN_PX + first * advance,
                                 rect.top() + 1 + self._ascent), text)


def _line_view(model: ConsoleModel) -> QTableView:
    """One column of fixed-height rows, no headers, no grid: a table view lays out and scrolls
    thousands of rows in constant time (a list view relays every row out on each insert)."""
    view = QTableView(objectName="consoleView")
    view.setModel(model)
    view.setItemDelegate(_LineDelegate(model, view))
    font = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
    view.setFont(font)
    view.setShowGrid(False)
    view.setWordWrap(False)
    view.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
    view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
    view.setHorizontalScrollMode(QAbstractItemView.ScrollMode.ScrollPerPixel)
    view.setTextElideMode(Qt.TextElideMode.ElideRight)
    rows, columns = view.verticalHeader(), view.horizontalHeader()
    rows.hide()
    columns.hide()
    metrics = view.fontMetrics()
    rows.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
    rows.setDefaultSectionSize(metrics.lineSpacing() + 2)
    columns.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
    columns.setDefaultSectionSize(metrics.horizontalAdvance("0") * LINE_CHARS)
    return view
