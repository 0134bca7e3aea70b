"""`jaxsusp explore` on a port that is taken says so in one line and exits 2 (issue 27:
failure is a message, not a traceback)."""

import socket

from jaxsusp import cli


def test_a_taken_port_is_one_line_and_exit_status_2(capsys):
    with socket.socket() as taken:
        taken.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        taken.bind(("localhost", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert cli.main(["explore", "--port", str(port), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert f"jaxsusp explore: error: cannot listen on port {port}" in err, err
    assert "--port N" in err and "Traceback" not in err
