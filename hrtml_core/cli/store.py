"""`hrtml store`: upgrade a store file to this hrtml's schema (reading commands never do)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from hrtml_core.cli.common import fail

store_app = typer.Typer(help="Store files: upgrade an older one to this hrtml's schema.",
                        no_args_is_help=True)


@store_app.command("upgrade")
def upgrade_command(
    db: Annotated[Path, typer.Argument(help="An hrtml store file (from eval, play or a study).")],
    compact: Annotated[bool, typer.Option(
        "--compact", help="Also rewrite backend calls kept inline (an older store's, or "
        "--store-calls full) the compact way, and shrink the file.")] = False,
) -> None:
    """Bring an older store to this hrtml's schema version, keeping every row.

    `hrtml report` reads stores as they are and names this command for one too old
    to read; eval, play and study upgrade the stores they write into themselves.
    With --compact, calls answered by the rules backend drop their request and every
    other text is kept once, compressed (docs/store.md); reports and replays read the
    same.
    """
    import sqlite3

    from hrtml_core.errors import HrtmlError
    from hrtml_core.store import SCHEMA_VERSION, Store
    from hrtml_core.store.queries import connect_readonly
    from hrtml_core.store.schema import identify

    if not db.is_file():
        raise fail(f"no store at {db}: the file does not exist")
    try:
        conn = connect_readonly(db)
        try:
            before = identify(conn, str(db))
        finally:
            conn.close()
        if before == 0:
            raise fail(f"{db} is empty, not an hrtml store (eval, play and study create stores)")
        with Store(db) as store:
            compacted = store.compact_calls() if compact else None
    except HrtmlError as error:
        raise fail(error) from None
    except sqlite3.DatabaseError as error:
        raise fail(f"cannot read the store {db}: {error}") from None
    if before == SCHEMA_VERSION:
        typer.echo(f"{db} is at schema version {SCHEMA_VERSION} already")
    else:
        typer.echo(f"{db}: schema version {before} -> {SCHEMA_VERSION}")
    if compacted is not None:
        typer.echo(f"{db}: {compacted} backend calls compacted "
                   f"({db.stat().st_size / 1e6:.1f} MB now)")
