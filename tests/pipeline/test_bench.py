"""The bench's report: the median of repeated runs, and its lines."""

from gesticulate.pipeline.bench import format_bench, median_run


def _run(total: float) -> dict:
    return {"audio_s": 60.0, "total_s": total, "real_time_factor": total / 60.0, "load_s": 1.0,
            "stages_s": {"transcribe": total / 2, "first_piece": 1.5}, "peak_rss_mb": 900.0,
            "peak_worker_rss_mb": 0.0, "frames": 1800, "words": 150, "placements": 5}


def test_median_run_is_the_middle_run_with_every_total_beside_it() -> None:
    runs = [_run(9.0), _run(7.0), _run(12.0)]
    med = median_run(runs)
    assert med["total_s"] == 9.0
    assert med["runs_s"] == [9.0, 7.0, 12.0]


def test_median_run_of_an_even_count_is_the_lower_middle() -> None:
    assert median_run([_run(8.0), _run(6.0), _run(10.0), _run(7.0)])["total_s"] == 7.0


def test_format_bench_says_the_runs_of_a_repeated_case() -> None:
    report = {"speech": "s.wav", "cpus": "2 CPUs", "threads": 2, "asr": "whisper", "repeats": 3,
              "streamed": median_run([_run(9.0), _run(7.0), _run(12.0)]),
              "cold_cli": {"total_s": 11.0, "runs_s": [11.0, 10.0, 13.0], "vs_warm": 1.22}}
    text = format_bench(report)
    assert "median of 3 runs: 9.00, 7.00, 12.00" in text
    assert "1.22 x the warm time (medians; runs 11.00, 10.00, 13.00)" in text
    assert "first piece after 1.50 s" in text
