#!/bin/sh
# A signal that ends the CLI while it writes its outputs leaves no temporary file and no output:
#   signal_during_write.sh STARHORIZON DECK WORK SIGNAL
# TERM, INT, HUP: `process x.deck --report out.txt --json json.fifo` writes the report's
# temporary file (.out.txt.XXXXXX), then waits for a reader of the FIFO; the signal is sent then.
# PIPE: `process x.deck --csv out.csv --json -` into a reader that goes away after one byte: the
# JSON on standard output (written after the files' temporaries) gets SIGPIPE.
set -u
cli=$1 deck=$2 work=$3 signal=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
cp "$deck" x.deck || exit 1

fail() {
    echo "signal_during_write.sh ($signal): $*" >&2
    ls -la >&2
    exit 1
}
leftovers() {
    ls -A | grep -E '^\..+\.[A-Za-z0-9]{6}$'
}

if [ "$signal" = PIPE ]; then
    # (a shell's pipeline: the CLI's SIGPIPE is its default action, as a user's shell leaves it)
    "$cli" process x.deck --csv out.csv --json - | head -c 1 >/dev/null
    [ -e out.csv ] && fail "out.csv was published"
    [ -n "$(leftovers)" ] && fail "temporary files left: $(leftovers)"
    exit 0
fi

mkfifo json.fifo || exit 1
# A background command of a shell ignores SIGINT: give it the default action, as in a terminal.
env --default-signal="$signal" "$cli" process x.deck --report out.txt --json json.fifo 2>err.txt &
pid=$!
tries=0
while [ -z "$(leftovers)" ]; do
    tries=$((tries + 1))
    if [ "$tries" -gt 400 ]; then
        kill -KILL "$pid"
        fail "no temporary file after 20 s: $(cat err.txt)"
    fi
    sleep 0.05
done
kill -s "$signal" "$pid"
wait "$pid"
status=$?
case "$signal" in
    HUP) expected=129 ;;
    INT) expected=130 ;;
    TERM) expected=143 ;;
    *) fail "unknown signal" ;;
esac
[ "$status" -eq "$expected" ] || fail "exit status $status, expected $expected (killed by SIG$signal): $(cat err.txt)"
[ -e out.txt ] && fail "out.txt was published"
[ -n "$(leftovers)" ] && fail "temporary files left: $(leftovers)"
exit 0
