from gesticulate.cli import main


def test_list_and_show(library, capsys):
    assert main(["library", "list", "--source", "authored"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == ["id", "type", "source", "duration"]
    rows = out[1:-1]
    assert len(rows) == sum(u.source == "authored" for u in library.units)
    first = library.units[0]
    assert rows[0].split()[:3] == [first.id, first.type, "authored"]
    assert main(["library", "show", first.id]) == 0
    shown = capsys.readouterr().out
    assert first.sentences[0] in shown and first.licence in shown


def test_show_unknown_id(library, capsys):
    assert main(["library", "show", "99999_NOTHING"]) == 2
    assert "no gesture unit" in capsys.readouterr().err
