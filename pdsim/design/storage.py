"""The optimiser's study, kept by optuna in ``study.db``, an SQLite file in the output: checked before
optuna opens it, made or resumed, and refused if it is another design's.

A killed optimiser resumes where it stopped because its study is in this file; the file is therefore
checked as any file a user may hand pdsim (a link, a FIFO, another program's database is refused, never
written), and the study records a fingerprint of its design file, so that another design's output is
not resumed as this one's.
"""

from __future__ import annotations

from pathlib import Path

from pdsim.design.spec import Plan

STUDY = "study.db"
SQLITE_MAGIC = b"SQLite format 3\x00"


def url(output: Path) -> str:
    """The study's SQLite URL, its file checked first: a symbolic link is not followed (it could point at
    any file, which SQLite would then write), a FIFO or a directory is refused, and a file that is not
    SQLite is named as such; a new study's file is created here, never through a link."""
    import os

    from pdsim import files
    from pdsim.errors import StudyFileError

    db = Path(output) / STUDY
    if db.is_symlink():
        raise StudyFileError(db, "is a symbolic link; pdsim keeps its study in a file of its own (remove the "
                             "link, or give another output)")
    if os.path.lexists(db):
        fd = files.open_regular(db, StudyFileError)
        try:
            head = os.read(fd, len(SQLITE_MAGIC))
        finally:
            os.close(fd)
        if head and head != SQLITE_MAGIC:
            raise StudyFileError(db, "is not an SQLite database (an optimiser's study); move it away to start "
                                 "the study again")
        if head:
            _refuse_foreign_tables(db)
    else:
        os.close(os.open(db, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644))
    return f"sqlite:///{db}"


def _refuse_foreign_tables(db: Path) -> None:
    """An SQLite file that holds tables but not optuna's is someone's database: optuna would add its
    tables to it. Read only, so that nothing is written to it."""
    import sqlite3
    from urllib.parse import quote

    from pdsim.errors import StudyFileError

    con = sqlite3.connect(f"file:{quote(str(db))}?mode=ro", uri=True)
    try:
        tables = {row[0] for row in con.execute("select name from sqlite_master where type = 'table'")}
    except sqlite3.Error as err:
        raise StudyFileError(db, f"is a damaged SQLite database ({err}); move it away to start the study "
                             "again") from None
    finally:
        con.close()
    if tables and "studies" not in tables:
        shown = ", ".join(sorted(tables)[:4])
        raise StudyFileError(db, f"is an SQLite database of other tables ({shown}), not an optimiser's study; "
                             "pdsim does not write into it (give another output)")


def fingerprint(plan: Plan) -> str:
    """What a study's designs depend on (not the budget, which a resumed study may raise)."""
    import hashlib
    import json

    envelope = None if plan.envelope is None else repr(plan.envelope)
    what = [plan.base, plan.space, plan.objective, plan.frequency_hz, plan.accel_g, plan.seeds, envelope]
    if plan.envelope is not None and plan.envelope.adaptive:  # so do studies of a grid, as before
        what.append(list(plan.envelope.adaptive))
    if plan.operating:  # studies made before an operating point could be searched keep their fingerprint
        what.append(plan.operating)
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()[:16]


def open_study(plan: Plan):
    """The optimiser's study in the output, made or resumed; a :class:`StudyFileError` if its file is
    damaged or holds another design's study."""
    import optuna
    import sqlalchemy.exc

    from pdsim.errors import StudyFileError

    db = plan.output / STUDY
    try:
        study = optuna.create_study(study_name="pdsim", storage=url(plan.output), direction="maximize",
                                    load_if_exists=True, sampler=optuna.samplers.TPESampler(
                                        seed=1, n_startup_trials=min(5, plan.trials)))
        trials = study.trials
        recorded = study.user_attrs.get("design")
        if recorded is None:
            study.set_user_attr("design", fingerprint(plan))
    except (sqlalchemy.exc.SQLAlchemyError, optuna.exceptions.OptunaError, RuntimeError, ValueError,
            KeyError, TypeError) as err:
        raise StudyFileError(db, f"is damaged or not pdsim's optimiser study ({type(err).__name__}: "
                             f"{str(err).splitlines()[0] if str(err) else ''}); move it away to start the study "
                             "again") from None
    if recorded is not None and recorded != fingerprint(plan):
        raise StudyFileError(db, f"holds the study of another design ({len(trials)} trials): its base, space, "
                             "objective or seeds differ from this file's; give another output, or move the "
                             "study away to start again")
    return study
