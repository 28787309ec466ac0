"""fedrl report: the paper's figures and tables regenerated from fedrl run and sweep directories.

analysis/report.py is the entry point: it checks that matplotlib and numpy import, selects
matplotlib's Agg backend (files only, no display), puts analysis/ on sys.path (for gfunc) and
calls cli.main. The modules:

    inputs     reading run and sweep directories (summary.json, aggregate.csv, results.csv and
               the CSVs a run writes over training) into Input and Config objects
    formats    how numbers, names and figure file names are shown
    document   the Markdown being written (lines, tables, figure files) and the table of all
               configs of an input
    figures    the figures of one input: p_sa bars and lines, consensus, returns, intervals
    detection  detection trade-offs: r_th, and each detector's latency against false alarms
               per network
    paper      the paper's numbers beside ours, and its g(lambda, n) figures
    grid       the attack x defense grid
    benchmark  the detection benchmark: per detector and cell against the bar, worst case, rank
    build      the section of each input and the assembly of report.md
    cli        the command line
"""
