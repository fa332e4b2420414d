#!/usr/bin/env sh
# Calibrate an athlete and compare pacing plans through the PacingLab API, with curl.
#
#   export BASE_URL=http://127.0.0.1:8000
#   export TOKEN=$(.venv/bin/pacinglab tokens create --email coach@demo.pacinglab.org)
#   sh docs/examples/curl.sh [3MT_FILE [COURSE_FILE]]
#
# Creates an athlete, uploads a 3-minute all-out test and waits for its fit, applies it,
# uploads a course, solves two (athlete, course) pairs in one batch and saves both plans as
# plan-<solve id>.csv in the current folder. Without files it writes its own (3mt.csv: CP 260 W,
# AWC 9,000 J, alpha 0.04 1/s by Eq. 5; course.csv: a rolling 12 km) with awk. JSON is read
# with python3, which PacingLab needs anyway.
set -eu

BASE_URL=${BASE_URL:-http://127.0.0.1:8000}
API="$BASE_URL/api/v1"
: "${TOKEN:?set TOKEN to an API token: pacinglab tokens create --email YOU}"
AUTH="Authorization: Bearer $TOKEN"

# field KEY...: one value of the JSON document on standard input, e.g. `field result fit cp_w`.
field() {
    python3 -c 'import json, sys
value = json.load(sys.stdin)
for key in sys.argv[1:]:
    value = value[int(key)] if isinstance(value, list) else value[key]
print(f"{value:.6g}" if isinstance(value, float) else value)' "$@"
}

# call METHOD PATH [curl options]: the answer's body; on an error status, print the problem
# document (RFC 9457) and stop. (Keep its answer in a variable before reading fields of it, so
# that `set -e` stops the script at a failed call.)
call() {
    method=$1 path=$2
    shift 2
    body=$(curl -sS -X "$method" -H "$AUTH" -w '\n%{http_code}' "$@" "$API$path")
    status=$(printf '%s' "$body" | tail -n 1)
    body=$(printf '%s' "$body" | sed '$d')
    case $status in
        2??) printf '%s' "$body" ;;
        *) echo "$method $path: $status $body" >&2; exit 1 ;;
    esac
}

# wait_done PATH: poll a lab test or solve until it is done; its final document.
wait_done() {
    while :; do
        document=$(call GET "$1")
        case $(printf '%s' "$document" | field status) in
            done) printf '%s' "$document"; return ;;
            failed) echo "$1 failed: $(printf '%s' "$document" | field error)" >&2; exit 1 ;;
        esac
        sleep 0.5
    done
}

test_file=${1:-}
course_file=${2:-}
if [ -z "$test_file" ]; then
    test_file=3mt.csv
    awk 'BEGIN {
        cp = 260; w = 9000; spent = 1 - exp(-0.04); print "time_s,power_w"
        for (t = 0; t < 1080; t++) {
            if (t < 600) p = 0.5 * cp
            else if (t < 780) { p = cp + spent * w; w -= spent * w }
            else p = 0.4 * cp
            printf "%d,%.1f\n", t, p
        }
    }' > "$test_file"
fi
if [ -z "$course_file" ]; then
    course_file=course.csv
    awk 'BEGIN {
        pi = atan2(0, -1); print "distance_m,elevation_m"
        for (d = 0; d <= 12000; d += 25)
            printf "%d,%.2f\n", d, 100 + 30 * sin(2 * pi * d / 4000) + 8 * sin(2 * pi * d / 900)
    }' > "$course_file"
fi

me=$(call GET /users/me)
echo "signed in as $(printf '%s' "$me" | field email)"

athlete=$(call POST /athletes -H 'Content-Type: application/json' \
    -d '{"name": "Example rider", "profile": {"cp_w": 250, "awc_j": 10000, "mass_kg": 68}}')
athlete_id=$(printf '%s' "$athlete" | field id)
echo "athlete $athlete_id"

upload=$(call POST "/athletes/$athlete_id/tests" -F "file=@$test_file" -F kind=3mt)
test_id=$(printf '%s' "$upload" | field id)
fitted=$(wait_done "/tests/$test_id")
echo "3MT $test_id: CP $(printf '%s' "$fitted" | field result fit cp_w) W," \
    "AWC $(printf '%s' "$fitted" | field result fit awc_j) J"
call POST "/tests/$test_id/apply" > /dev/null
echo "applied to athlete $athlete_id"

other=$(call POST /athletes -H 'Content-Type: application/json' \
    -d '{"name": "Sub 14", "profile": {"cp_w": 242, "awc_j": 7841, "alpha_per_s": 0.0441,
         "recovery_a": 0.0772, "recovery_b_w": 222.5}}')
other_id=$(printf '%s' "$other" | field id)

course=$(call POST /courses -F "file=@$course_file")
course_id=$(printf '%s' "$course" | field id)
echo "course $course_id"

batch=$(call POST /solves/batch -H 'Content-Type: application/json' -d "{
    \"pairs\": [{\"athlete_id\": $athlete_id, \"course_id\": $course_id},
              {\"athlete_id\": $other_id, \"course_id\": $course_id}],
    \"options\": {\"preset\": \"default\"}}")
echo "batch $(printf '%s' "$batch" | field batch_id)"

for index in 0 1; do
    solve_id=$(printf '%s' "$batch" | field solves "$index" id)
    solved=$(wait_done "/solves/$solve_id")
    finish=$(printf '%s' "$solved" | field result total_time_s)
    call GET "/solves/$solve_id/plan?format=csv" > "plan-$solve_id.csv"
    echo "solve $solve_id: finish $finish s; plan in plan-$solve_id.csv"
done
