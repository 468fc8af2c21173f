"""``drake-mon sweep CAMPAIGN.yaml -o DIR [--workers N] [--scheduler ADDRESS]``: a campaign
run (or resumed) by :func:`drake_mon.campaign.runner.run_campaign`."""

from __future__ import annotations

from drake_mon.campaign.runner import run_campaign


def sweep_command(args):
    """Runs the campaign ``args.campaign`` into ``args.output`` and prints its counts.

    Args:
        args: the parsed command line (campaign, output, workers, scheduler:
            at most one of the last two, as the parser enforces).
    """
    result = run_campaign(args.campaign, args.output, workers=args.workers,
                          scheduler=args.scheduler)
    n_failed = result.n_runs - result.successes - result.errors
    print(f"campaign: {result.n_runs} runs ({result.computed} run now, {result.resumed} "
          f"resumed), {result.successes} successful missions, {n_failed} failed, "
          f"{result.errors} errors, in {result.seconds:.1f} s; wrote {result.summary_csv}")
