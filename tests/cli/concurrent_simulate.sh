#!/bin/sh
# Two commands that write the same outputs at once publish one's set or the other's, never a
# deck of one run with the truth of the other:
#   concurrent_simulate.sh STARHORIZON SCENARIO WORK TRIES
# Each try runs `simulate SCENARIO --deck same.deck` with seeds 1 and 2 at once; afterwards
# same.deck and same.deck.truth.json must both be seed 1's or both seed 2's.
set -u
cli=$1 scenario=$2 work=$3 tries=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

for seed in 1 2; do
    # (the deck's source is its file's name: each run below names it same.deck)
    "$cli" simulate "$scenario" --seed "$seed" --deck same.deck || exit 1
    mv same.deck "seed$seed.same.deck" && mv same.deck.truth.json "seed$seed.same.truth.json" || exit 1
done
cmp -s seed1.same.deck seed2.same.deck && { echo "seeds 1 and 2 give the same deck" >&2; exit 1; }

mixed=0
i=0
while [ "$i" -lt "$tries" ]; do
    i=$((i + 1))
    "$cli" simulate "$scenario" --seed 1 --deck same.deck &
    first=$!
    "$cli" simulate "$scenario" --seed 2 --deck same.deck &
    second=$!
    wait "$first" || { echo "try $i: seed 1 failed" >&2; exit 1; }
    wait "$second" || { echo "try $i: seed 2 failed" >&2; exit 1; }
    whole=no
    for seed in 1 2; do
        if cmp -s same.deck "seed$seed.same.deck" && cmp -s same.deck.truth.json "seed$seed.same.truth.json"; then
            whole=yes
        fi
    done
    [ "$whole" = yes ] || mixed=$((mixed + 1))
done
leftovers=$(ls -A | grep -E '^\..+\.[A-Za-z0-9]{6}$')
[ -z "$leftovers" ] || { echo "temporary files left: $leftovers" >&2; exit 1; }
if [ "$mixed" -gt 0 ]; then
    echo "$mixed of $tries tries left a deck and a truth file of different runs" >&2
    exit 1
fi
echo "$tries tries, each a whole set"
