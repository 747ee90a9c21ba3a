"""Date stamps of the documents, like the published generator's: 21-Mar-2025 17:33:00 (UTC, English months).

A document's stamp is, in this order: the spec's meta.datetime, the environment variable SOURCE_DATE_EPOCH
(reproducible builds), else the current time. Validation happens when a spec is loaded and before any work
starts, so a bad date never surfaces after a long derivation.
"""

from __future__ import annotations

import calendar
import os
import re
import time

from chaindyn_cli.errors import ChaindynError

MONTHS: tuple[str, ...] = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
EXAMPLE = "21-Mar-2025 17:33:00"
#: Any stamp a document may carry (what `diff` and `regenerate` recognise as the stamp, not content).
#: Digits are ASCII (re.ASCII): \d took Arabic-Indic and full-width ones, written into headers that pdflatex
#: cannot typeset (a master's PDF then failed long after the spec was read).
STAMP = re.compile(r"\b\d{1,2}-[A-Z][a-z]{2}-\d{4} \d{1,2}:\d{2}(?::\d{2})?\b", re.ASCII)
_PARTS = re.compile(r"(\d{1,2})-([A-Za-z]{3})-(\d{4}) (\d{1,2}):(\d{2})(?::(\d{2}))?", re.ASCII)
_ISO = re.compile(r"(\d{4})-(\d{2})-(\d{2})(?:[ T](\d{1,2}):(\d{2})(?::(\d{2}))?)?", re.ASCII)
#: SOURCE_DATE_EPOCH as the reproducible-builds specification has it: ASCII decimal digits (int() read
#: Arabic-Indic digits and 1_000 too)
_SECONDS = re.compile(r"-?[0-9]+")


def restamped(old: str, new: str, stamp: str) -> bool:
    """Whether `old` is `new` with its every `stamp` (the one a run writes throughout) another single stamp:
    a file that differs from this run's only in when it was stamped. A date elsewhere (in a title) is
    content: it must be equal."""
    pieces = new.split(stamp)
    if len(pieces) < 2:
        return False
    found = STAMP.match(old, len(pieces[0]))
    return found is not None and old.startswith(pieces[0]) and old == found.group(0).join(pieces)


class StampError(ChaindynError):
    """SOURCE_DATE_EPOCH that is not a whole number of seconds: bad input, wherever a command reads it."""


def datetime_problem(text: str) -> str | None:
    """Why text is not a stamp like 21-Mar-2025 17:33:00 (a real day and time), or None when it is one."""
    match = _PARTS.fullmatch(text)
    if match is None:
        iso = _ISO.fullmatch(text)
        hint = ""
        if iso and 1 <= int(iso.group(2)) <= 12:
            day, month, year = int(iso.group(3)), MONTHS[int(iso.group(2)) - 1], iso.group(1)
            clock = f"{int(iso.group(4)):02d}:{iso.group(5)}:{iso.group(6) or '00'}" if iso.group(4) else "00:00:00"
            hint = f"; write {day:02d}-{month}-{year} {clock}"
        return f"must look like {EXAMPLE} (day-month-year hours:minutes:seconds, UTC), got {text!r}{hint}"
    day, month, year, hour, minute = (match.group(k) for k in range(1, 6))
    second = match.group(6) or "0"
    if month not in MONTHS:
        return f"month {month!r} must be one of {', '.join(MONTHS)}, got {text!r}"
    last = calendar.monthrange(int(year), MONTHS.index(month) + 1)[1]
    if not 1 <= int(day) <= last:
        return f"day {int(day)} does not exist in {month} {year}, got {text!r}"
    if int(hour) > 23 or int(minute) > 59 or int(second) > 59:
        return f"time {hour}:{minute}:{second.zfill(2)} is not a time of day, got {text!r}"
    return None


def format_epoch(epoch: float) -> str:
    """21-Mar-2025 17:33:00 in UTC, with English month names whatever the locale."""
    t = time.gmtime(epoch)
    return f"{t.tm_mday:02d}-{MONTHS[t.tm_mon - 1]}-{t.tm_year} {t.tm_hour:02d}:{t.tm_min:02d}:{t.tm_sec:02d}"


#: 31-Dec-9999 23:59:59 UTC: the last stamp with a four-digit year, as the documents' headers write it
LAST_EPOCH = 253402300799


def source_date_epoch() -> str | None:
    """The stamp SOURCE_DATE_EPOCH asks for, None when it is unset or empty; StampError when it is not valid."""
    value = os.environ.get("SOURCE_DATE_EPOCH")
    if value is None or not value.strip():
        return None
    if not _SECONDS.fullmatch(value.strip()):
        raise StampError(f"SOURCE_DATE_EPOCH={value!r} is not a whole number of seconds since 1970 (UTC)")
    seconds = int(value.strip())
    if not 0 <= seconds <= LAST_EPOCH:  # before 1970 is no build date; after 9999 no four-digit year
        raise StampError(f"SOURCE_DATE_EPOCH={value!r} is outside 0 .. {LAST_EPOCH} (1970 to the end of 9999, UTC)")
    return format_epoch(seconds)


def epoch_of(stamp: str) -> int:
    """The seconds since 1970 (UTC) of a stamp such as 21-Mar-2025 17:33:00 (seconds may be left out), as
    SOURCE_DATE_EPOCH gives them to pdfTeX: a PDF then bears its document's date, whenever it is built."""
    match = _PARTS.fullmatch(stamp)
    if match is None or datetime_problem(stamp) is not None:
        raise ValueError(f"not a stamp like {EXAMPLE}: {stamp!r}")
    day, month, year, hour, minute = (match.group(k) for k in range(1, 6))
    moment = (int(year), MONTHS.index(month) + 1, int(day), int(hour), int(minute), int(match.group(6) or 0))
    return calendar.timegm(moment)


def now() -> str:
    """The current time as a stamp (UTC)."""
    return format_epoch(time.time())


def resolve(meta_datetime: str | None) -> tuple[str, bool]:
    """(stamp, fixed): the spec's date, else SOURCE_DATE_EPOCH, else the clock; fixed is False for the clock."""
    if meta_datetime is not None:
        return meta_datetime, True
    epoch = source_date_epoch()
    if epoch is not None:
        return epoch, True
    return now(), False
