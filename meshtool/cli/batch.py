"""meshtool batch INPUTS... -- COMMAND [ARGS...]: one command over many meshes (meshtool.batch)."""

from __future__ import annotations

import os

import click

from . import common
from .outputs import InputArgument, InputOption, OutputOption


class _BatchCommand(click.Command):
    """Everything after the first `--` is the command to run, kept for the callback untouched."""

    def parse_args(self, ctx, args):
        if "--" in args:
            i = args.index("--")
            args, common.State.of(ctx).batch_command = args[:i], args[i + 1:]
        return super().parse_args(ctx, args)


def _default_jobs() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@click.command("batch", cls=_BatchCommand, epilog="""\b
Examples:
  meshtool batch data/cube.obj data/sphere.obj --jobs 2 -- info --json
  meshtool batch assets/ --out 'out/{relpath}' --report run.jsonl -- normals --crease 30
  meshtool batch samples/ --junit diff.xml -- diff {path} golden/{relpath} --max-hausdorff 1e-6
  meshtool batch s3://bucket/in/ --scheduler tcp://head:8786 --out 's3://bucket/out/{relpath}' -- triangulate
""")
@click.argument("inputs", nargs=-1, type=str, metavar="INPUTS...", cls=InputArgument)
@click.option("--pattern", default="*.obj", show_default=True, metavar="GLOB",
              help="File names searched for in directories.")
@click.option("--from-list", type=click.Path(exists=True, dir_okay=False), default=None, metavar="FILE",
              cls=InputOption,
              help="Also the paths in FILE, one per line.")
@click.option("--out", default=None, metavar="TEMPLATE", cls=OutputOption, template=True,
              help="Each item's -o, e.g. 'out/{relpath}' (its directories are created).")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None, metavar="N",
              help="Worker processes (default: the CPUs this process may use).")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None, metavar="S",
              help="Seconds an item may take; its worker is then killed and replaced (status timeout).")
@click.option("--retries", type=click.IntRange(min=0), default=0, show_default=True, metavar="N",
              help="Run an item again up to N times when its worker died under it.")
@click.option("--fail-fast", is_flag=True, help="Start no more items after the first that is not ok.")
@click.option("--report", type=click.Path(dir_okay=False), default=None, metavar="FILE.jsonl",
              cls=OutputOption, content="jsonl", strict=True,
              help="One JSON line per item as it finishes.")
@click.option("--junit", type=click.Path(dir_okay=False), default=None, metavar="FILE.xml",
              cls=OutputOption, content="junit", strict=True,
              help="A JUnit XML file: one testcase per item.")
@click.option("--resume", is_flag=True,
              help="With --report: skip items the report has as ok whose output is newer than the input.")
@click.option("--progress", type=click.Choice(["auto", "bar", "plain", "none"]), default="auto",
              show_default=True, help="auto: a bar on a terminal, else a line every 10% or 10 s.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on a dask.distributed scheduler (tcp://host:8786), or 'local' (a LocalCluster).")
@common.global_options()
@click.pass_context
def command(ctx, inputs, pattern, from_list, out, jobs, timeout, retries, fail_fast, report, junit,
            resume, progress, scheduler):
    """Run `meshtool COMMAND ARGS` on every input, in long-lived worker processes.

    INPUTS are files, directories (searched recursively for --pattern), globs or fsspec URLs.
    ARGS may use {path}, {name}, {stem}, {dir} and {relpath}; without any, the input path is the
    last argument. Exit: the worst item's: 0 all ok, 1 a check failed, 3 bad input or a timeout,
    4 a crash.
    """
    from ..batch import run_batch

    cmd = common.State.of(ctx).batch_command
    if not cmd:
        raise click.UsageError("give the command to run after `--`, e.g. `meshtool batch dir/ -- info`")
    for path, option in ((report, "--report"), (junit, "--junit")):
        if path is not None:
            common.check_extra_output(path, option, ".jsonl" if option == "--report" else ".xml")
    code = run_batch(inputs, cmd, pattern=pattern, from_list=from_list, out=out,
                     jobs=jobs or _default_jobs(), timeout=timeout, retries=retries, fail_fast=fail_fast,
                     report=report, junit=junit, resume=resume,
                     progress="none" if common.quiet() else progress, scheduler=scheduler,
                     show_summary=not common.quiet())
    common.finish(code)
