openapi: 3.1.0
jsonSchemaDialect: https://json-schema.org/draft/2020-12/schema
info:
  title: gyrocast
  version: 0.1.0
  license:
    name: MIT OR Apache-2.0
    identifier: MIT OR Apache-2.0
  summary: Dynamic Allan variance, IEEE Std 952 coefficients and grey GM(1,1) forecasts for gyroscope test labs.
  description: |
    gyrocast stores gyro recordings (runs), analyses each one in a durable
    background job (overlapping Allan deviation per frame, IEEE Std 952
    five-term fit) and forecasts every coefficient's history with the
    classic or the improved grey GM(1,1) model.

    Units, everywhere: rates in deg/h, angles in arcsec, Allan deviation in
    deg/h, tau and durations in s, sample rates in Hz, and the five IEEE 952
    coefficients Q arcsec, N deg/sqrt(h), B deg/h, K deg/h/sqrt(h),
    R deg/h^2. Times are RFC 3339 strings in UTC. Numbers that are not
    finite (NaN, +-inf) are written as JSON `null`.

    Every error is an RFC 9457 `application/problem+json` document with
    `type` (`/problems/<slug>`), `title`, `status` and a `detail` that names
    the offending parameter, line or column. Unknown query parameters are
    refused with 400 on every endpoint that takes a query string. Every
    response carries an `x-request-id` header: a client-sent one is echoed
    when it is 1 to 128 characters of `A-Z a-z 0-9 . _ : -`, and replaced
    by a fresh id otherwise. Every response carries
    `X-Content-Type-Options: nosniff`.

    Edge checks, before authentication, on every endpoint:

    * On a loopback bind, `Host` must be a loopback name or address
      (`localhost`, `*.localhost`, `127.0.0.0/8`, `[::1]`) or a name the
      operator allowed with `--allow-host`; otherwise 421
      (`/problems/host-not-allowed`). This stops DNS rebinding.
    * A POST or DELETE whose `Origin` is not the server's own, or whose
      `Sec-Fetch-Site` is neither `same-origin` nor `none`, is 403
      (`/problems/cross-site`). So is a `multipart/form-data`,
      `application/x-www-form-urlencoded` or `text/plain` POST that has
      neither an `Authorization` header nor `X-Gyrocast-Client` (any value;
      `X-Requested-With` also counts): a cross-site HTML form can send such
      a post but cannot add either header. curl users of multipart batches
      on a keyless server add `-H 'X-Gyrocast-Client: curl'`.
    * More than 64 header fields or 32 KiB of request line and headers:
      431 (`/problems/headers-too-large`).
    * Two `Authorization` headers: 400.
    * A `Content-Length` above the body limit: 413 at once, before any of
      the body is read.
    * `Content-Encoding: gzip` or `zstd` bodies are decoded, and the body
      limit counts decoded bytes (a zip bomb gets 413); `identity` is
      ignored; any other coding, or several, is 415
      (`/problems/unsupported-encoding`).

    Example: upload a 100 Hz two-axis rate recording in deg/s, wait for its
    job, then read the N (angle random walk) history:

    ```sh
    curl -sS -X POST --data-binary @run.csv -H 'Content-Type: text/csv' \
      -H 'Idempotency-Key: run-2026-01-02-a' \
      'http://localhost:8080/v1/gyros/SN1/runs?sample_rate_hz=100&input=rate&unit=deg/s&frame_s=20'
    # 202 Accepted, Location: /v1/jobs/1
    curl -sS http://localhost:8080/v1/jobs/1
    curl -sS 'http://localhost:8080/v1/gyros/SN1/coefficients?axis=x&coef=N'
    curl -sS 'http://localhost:8080/v1/gyros/SN1/forecast?axis=x&coef=N&model=improved&horizon=10'
    ```
servers:
  - url: http://localhost:8080
tags:
  - name: ops
    description: Liveness, readiness, metrics and this document.
  - name: gyros
    description: Gyros, their uploads, coefficient histories and forecasts.
  - name: runs
    description: Stored recordings and their analyses.
  - name: jobs
    description: The durable analysis queue and batches of jobs.
  - name: fleet
    description: Risk ranking across all gyros.
  - name: charts
    description: Server-rendered SVG charts.
  - name: dashboard
    description: The browser dashboard (static files).

security:
  - bearerKey: []

paths:
  /:
    get:
      tags: [dashboard]
      operationId: dashboard
      security: []
      summary: The browser dashboard
      description: The fleet table, gyro and run pages. Static and open; the data it shows is fetched from the API with the key the user enters (kept for the browser session, never put in a URL).
      responses:
        '200':
          description: The page.
          content:
            text/html:
              schema:
                type: string

  /dashboard/app.js:
    get:
      tags: [dashboard]
      operationId: dashboardScript
      security: []
      summary: The dashboard's script
      responses:
        '200':
          description: The script.
          content:
            text/javascript:
              schema:
                type: string

  /dashboard/app.css:
    get:
      tags: [dashboard]
      operationId: dashboardStyle
      security: []
      summary: The dashboard's style sheet
      responses:
        '200':
          description: The style sheet.
          content:
            text/css:
              schema:
                type: string

  /healthz:
    get:
      tags: [ops]
      operationId: healthz
      security: []
      summary: Liveness probe
      description: Answers as long as the process serves HTTP; touches no database.
      responses:
        '200':
          description: The process is alive.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Healthz'

  /readyz:
    get:
      tags: [ops]
      operationId: readyz
      security: []
      summary: Readiness probe
      description: Ready when the database answers a trivial query.
      responses:
        '200':
          description: The database answers.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readyz'
        '503':
          description: The database does not answer; retry after the given seconds (5).
          headers:
            Retry-After:
              $ref: '#/components/headers/RetryAfter'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/ProblemUnavailable'

  /metrics:
    get:
      tags: [ops]
      operationId: metrics
      summary: Prometheus metrics
      description: |
        Prometheus text exposition format 0.0.4: `gyrocast_queue_depth`
        (jobs queued/running), `gyrocast_upload_bytes_total` (bytes),
        `gyrocast_uploads_total`, `gyrocast_jobs_total` by outcome and the
        `gyrocast_job_duration_seconds` histogram (s).
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The metrics.
          content:
            text/plain:
              schema:
                type: string
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /openapi.yaml:
    get:
      tags: [ops]
      operationId: openapi
      security: []
      summary: This document
      responses:
        '200':
          description: The OpenAPI 3.1 description of the API, as compiled into the binary.
          content:
            application/yaml:
              schema:
                type: object
                required: [openapi, info, paths]

  /v1/gyros:
    get:
      tags: [gyros]
      operationId: listGyros
      summary: Every gyro
      description: Every gyro that has been uploaded to, ordered by serial. Takes no query parameter.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The gyros.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/GyroList'
        '400':
          $ref: '#/components/responses/BadParameter'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/gyros/{serial}:
    get:
      tags: [gyros]
      operationId: getGyro
      summary: One gyro's latest state
      description: |
        The latest analysed frame of each axis with its five coefficients,
        and the cached forecast grade of each coefficient by model
        (forecast `horizon` steps ahead, steps being frames).
      parameters:
        - $ref: '#/components/parameters/Serial'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The gyro.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/GyroDetail'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/gyros/{serial}/runs:
    post:
      tags: [gyros]
      operationId: uploadRun
      summary: Upload a recording (or a multipart batch of them)
      description: |
        The body is streamed through the parser and validated completely
        before anything is stored; a rejected upload leaves nothing behind.
        The run and its analysis job are stored in one transaction.

        * `text/csv`: an optional header row naming the columns (a `t` or
          `time` column in s is used to check the sample rate), then one row
          per sample.
        * `application/octet-stream`: raw little-endian samples, `axes`
          interleaved; `format` (f64le, f32le or i32le) is required. Or a
          ROS bag, `format=mcap` (ROS 2, MCAP storage) or `format=bag`
          (ROS 1): the `sensor_msgs/Imu` messages of one topic (`topic`),
          whose header stamps are the time column (rate, start, gaps and
          jitter come from them) and whose `angular_velocity` x, y, z are
          the axes gx, gy, gz in rad/s, so `input` and `unit` may be left
          out. A bag is parsed as it streams in, one record at a time.
        * `multipart/form-data`: several recordings at once, each part
          `text/csv` or `application/octet-stream` (a part without a content
          type is CSV unless `format` names a binary layout). All parts share
          the query parameters; the new jobs share a new batch. An
          `Idempotency-Key` applies to part k as `KEY#k`.

        An upload whose body and parameters (or whose `Idempotency-Key`
        with the same body) match a run already stored for this serial
        stores nothing and answers 200 with that run. A reused
        `Idempotency-Key` with another body or other parameters is 422. A
        label is set once: re-sending a stored body with a different
        `label` is 409 and changes nothing (re-send it without `label`, or
        with the same one, for the 200).

        The queue limit (`--max-queue`) is checked in the transaction that
        stores the jobs and counts every job the request adds: 503 with
        `Retry-After` while they would fit once the queue drains, 422 when
        the request alone holds more recordings than the limit.
      parameters:
        - $ref: '#/components/parameters/Serial'
        - name: sample_rate_hz
          in: query
          description: |
            Sample rate, Hz (positive, finite). Required for binary bodies.
            A CSV with a time column may leave it out: the rate is then
            measured from the column (the mean step of a record without
            gaps, else the median step, to 9 significant digits) and
            `timing.rate_source` says `time_column`. When given with a time
            column, the two must agree within 1 %.
          schema:
            type: number
            exclusiveMinimum: 0
        - name: input
          in: query
          description: |
            Required but for a bag (whose messages are rates, so it may
            only say `rate`). What each sample measures: `rate` (angular
            rate), `increment` (angle increment per sample) or `angle`
            (accumulated angle).
            Case-insensitive; `increments`, `delta` and `phase` are accepted
            as aliases.
          schema:
            $ref: '#/components/schemas/InputKind'
        - name: unit
          in: query
          description: |
            Required but for a bag (rad/s, the only unit it may say). Unit
            of the samples. Rates: deg/s, deg/h, rad/s. Increments:
            arcsec, deg, rad, urad. Angles: arcsec, deg, rad. A unit that
            does not fit `input` is refused (400). Case-insensitive; aliases
            dps, dph, asec, microrad, and the degree sign forms are accepted.
          schema:
            $ref: '#/components/schemas/Unit'
        - name: format
          in: query
          description: |
            File layout. Optional for text/csv (must then be `csv`),
            required for application/octet-stream (f64le, f32le, i32le,
            mcap for a ROS 2 bag, bag for a ROS 1 bag).
          schema:
            $ref: '#/components/schemas/Format'
        - name: axes
          in: query
          description: Number of interleaved axes in a binary body (CSV takes them from its columns).
          schema:
            type: integer
            minimum: 1
            maximum: 64
            default: 1
        - name: scale
          in: query
          description: Factor applied to every sample before the unit conversion (finite, non-zero).
          schema:
            type: number
            not:
              const: 0
            default: 1
        - name: time_column
          in: query
          description: |
            The CSV column that holds time (CSV only). By default a column
            named `t`, `time` or `timestamp` (any case) is time, with an
            optional unit as a suffix or in brackets: `time_s`,
            `timestamp_ns`, `Time (s)`, `t [ms]`; units s, ms, us, ns, min
            and h. `%time` and `field.header.stamp` (`rostopic echo -p`)
            are nanoseconds. A named column's unit comes from its name,
            else seconds. A first time between 1973 and 2286 is read as a
            Unix time and, without `started_at`, starts the run. A name not
            in the header is 422, listing the header's columns.
          schema:
            type: string
            minLength: 1
        - name: columns
          in: query
          description: |
            The CSV columns that are gyro axes, comma-separated, in the
            order to store them, e.g. `gx,gy,gz` (CSV only). Other columns
            are not read, so they may hold text. By default every column
            that is not time is an axis. A name not in the header is 422,
            listing the header's columns.
          schema:
            type: string
            minLength: 1
        - name: topic
          in: query
          description: |
            The IMU topic of a bag (sensor_msgs/Imu messages; bags only,
            422 otherwise). By default the bag's only IMU topic; a bag with
            several is 422, listing them, as is a topic it does not have.
          schema:
            type: string
            minLength: 1
        - name: gaps
          in: query
          description: |
            What to do when the CSV's time column has gaps (steps over 1.5
            sample periods). `refuse` (the default): 422, naming the first
            gap's sample and time. `split`: each gap-free stretch at least
            one frame long becomes a run of its own, starting at its own
            time; the stretches are stored as a batch (202 with
            `UploadBatchAccepted`, its `dropped` listing the stretches
            shorter than a frame). A recording without gaps is stored as
            usual either way.
          schema:
            type: string
            enum: [refuse, split]
        - name: frame_s
          in: query
          description: |
            Length of one analysis frame, s (positive). A frame must hold at
            least 64 samples and the recording at least one frame; at most
            100 000 frames per axis and 300 000 per run are analysed (400
            above, naming the count it would have made).
          schema:
            type: number
            exclusiveMinimum: 0
            default: 20
        - name: started_at
          in: query
          description: RFC 3339 time the recording started, between 1970-01-01 and 2200-12-31 (default the first time of a CSV time column that holds Unix times, else the time of the upload); frame times are counted from it.
          schema:
            type: string
            format: date-time
            pattern: '^(19[7-9][0-9]|20[0-9]{2}|21[0-9]{2}|2200)-'
        - name: label
          in: query
          description: Free text kept with the run (1 to 200 characters of valid UTF-8; no control, bidirectional-control or invisible format characters).
          schema:
            type: string
            minLength: 1
            maxLength: 200
            pattern: '^[^\x00-\x1F\x7F-\x9F\u061C\u200B-\u200F\u2028-\u202E\u2060-\u206F\uFEFF]+$'
        - name: callback_url
          in: query
          description: |
            LIMS webhook: when the job ends (succeeded, failed or canceled)
            its result summary is POSTed here as JSON, signed with
            HMAC-SHA256 (`X-Gyrocast-Signature: sha256=<hex>`, plus
            `X-Gyrocast-Delivery` and `X-Gyrocast-Event: job.finished`),
            retried with exponential backoff until a 2xx answer (at most 10
            attempts). An absolute `http://` or `https://` URL of at most
            2000 characters, without control characters and without
            credentials (`user:password@` is refused: authenticate
            deliveries by their signature). Every new job of a multipart
            batch gets it; an upload answered 200 (already stored) creates
            no job and so no callback.

            The webhook policy refuses (400, naming the rule) targets that
            are loopback, private (RFC 1918, fc00::/7), shared (CGNAT,
            100.64.0.0/10), link-local, multicast, unspecified, 0.0.0.0/8
            or broadcast addresses, in any spelling (`2130706433`,
            `0177.0.0.1`, `127.1`, `[::ffff:127.0.0.1]` ...), the names
            `localhost` and `*.localhost`, and names that resolve only to
            such addresses, unless the operator allows them
            (`--webhook-allow`). The addresses are checked again when each
            delivery connects.
          schema:
            type: string
            format: uri
            minLength: 8
            maxLength: 2000
            pattern: '^[hH][tT][tT][pP][sS]?://[^\x00-\x1F\x7F-\x9F]+$'
        - name: Idempotency-Key
          in: header
          description: |
            A client key for this upload (1 to 200 visible ASCII characters).
            A repeated key with the same body and parameters answers 200
            with the run stored first under it; with another body or other
            parameters it is 422 and nothing is stored.
          schema:
            type: string
            minLength: 1
            maxLength: 200
            pattern: '^[\x21-\x7E]([\x20-\x7E]*[\x21-\x7E])?$'
      requestBody:
        required: true
        content:
          text/csv:
            schema:
              type: string
            example: |
              t,x,y
              0.00,0.0012,-0.0031
              0.01,0.0009,-0.0027
          application/octet-stream:
            schema:
              type: string
              format: binary
          multipart/form-data:
            schema:
              type: object
              description: One or more parts, each a recording; part names are free.
              additionalProperties:
                type: string
                format: binary
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The same recording (or idempotency key) was stored before; nothing new was written.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/UploadExisting'
        '202':
          description: |
            Stored; the analysis job is queued. For a single recording
            `Location` is the job (`/v1/jobs/{id}`); for a multipart batch
            it is the batch (`/v1/batches/{id}`).
          headers:
            Location:
              description: The job (single upload) or batch (multipart) to poll.
              schema:
                type: string
                pattern: '^/v1/(jobs|batches)/[1-9][0-9]*$'
          content:
            application/json:
              schema:
                oneOf:
                  - $ref: '#/components/schemas/UploadCreated'
                  - $ref: '#/components/schemas/UploadBatchAccepted'
        '400':
          description: |
            A query parameter (or the Idempotency-Key header) is missing,
            unknown, repeated or malformed, or `callback_url` is refused:
            its form, credentials in it, or the webhook policy (`detail`
            names the rule, e.g. "parameter callback_url: 127.0.0.1 is a
            loopback address; allow it with --webhook-allow"). Nothing is
            stored.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/ProblemBadParameter'
        '409':
          $ref: '#/components/responses/Conflict'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          $ref: '#/components/responses/BadData'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/gyros/{serial}/coefficients:
    get:
      tags: [gyros]
      operationId: coefficientHistory
      summary: One coefficient's history
      description: |
        Every frame's value of one coefficient on one axis, from all runs of
        the gyro, ordered by the frames' centre times.

        **CSV**: send `Accept: text/csv` to download this as CSV. CSV is
        chosen when `text/csv` (or `text/*`) is acceptable with a higher q
        than `application/json`, or the same q when JSON is reached only
        through a wildcard; anything else, including `*/*` and an `Accept`
        nothing satisfies, answers JSON (never 406).
      parameters:
        - $ref: '#/components/parameters/Serial'
        - $ref: '#/components/parameters/Axis'
        - $ref: '#/components/parameters/Coef'
        - name: from
          in: query
          description: Only frames centred at or after this RFC 3339 time (1970 to 2200).
          schema:
            type: string
            format: date-time
            pattern: '^(19[7-9][0-9]|20[0-9]{2}|21[0-9]{2}|2200)-'
        - name: to
          in: query
          description: Only frames centred at or before this RFC 3339 time (1970 to 2200).
          schema:
            type: string
            format: date-time
            pattern: '^(19[7-9][0-9]|20[0-9]{2}|21[0-9]{2}|2200)-'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The history.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CoefficientHistory'
            text/csv:
              schema:
                type: string
                description: |
                  RFC 4180 CSV, CRLF line ends: a header row `t,value_<unit>,std_error_<unit>,run_id,frame`
                  (e.g. `value_deg_per_sqrt_h` for N), then one row per point. Numbers
                  are written with shortest round-trip precision.
          headers:
            Content-Disposition:
              description: 'CSV answers only: `attachment; filename="..."` with a file name of letters, digits, `.`, `_` and `-`.'
              schema:
                type: string
            Vary:
              description: Always `accept`; JSON and CSV are two representations of one resource.
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/gyros/{serial}/forecast:
    get:
      tags: [gyros]
      operationId: forecastCoefficient
      summary: Grey forecast of one coefficient's history
      description: |
        Fits the model to the whole history and forecasts `horizon` frame
        steps past its last point, with 80 % and 95 % prediction intervals
        and, given `threshold`, the probability of exceeding it. With a
        holdout, the model fitted to all but the last `holdout` points
        forecasts them (`validation`), next to the naive baselines (mean,
        last value, line) and a skill score. `forecast_t` extrapolates the
        median frame spacing (`step_s`).
      parameters:
        - $ref: '#/components/parameters/Serial'
        - $ref: '#/components/parameters/Axis'
        - $ref: '#/components/parameters/Coef'
        - $ref: '#/components/parameters/Model'
        - $ref: '#/components/parameters/Threshold'
        - name: horizon
          in: query
          description: Forecast steps (frames) after the last point.
          schema:
            type: integer
            minimum: 0
            maximum: 1000
            default: 30
        - name: holdout
          in: query
          description: Last points held out for validation (0, or 2 up to the history length - 4; else 422).
          schema:
            type: integer
            minimum: 0
            maximum: 100000
            not:
              const: 1
            default: 0
        - name: last
          in: query
          description: Use only the last this many points of the history.
          schema:
            type: integer
            minimum: 4
            maximum: 1000000
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The forecast.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ForecastReport'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '422':
          $ref: '#/components/responses/BadData'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/gyros/{serial}/reanalyze:
    post:
      tags: [gyros]
      operationId: reanalyzeGyro
      summary: Analyse every run of a gyro again
      description: |
        Queues one job per run, all in a new batch, with new analysis
        parameters (each run keeps its own `frame_s` unless one is given).
        With `outdated=true`, only the runs an older analysis method
        produced (and no job is analysing again); when there are none, the
        answer is 200 with no batch.
        Takes no body. Frames start at whole samples: `step_s` below one
        sample period is 400, and so is a layout over 100 000 frames per
        axis or 300 000 per run (the detail names the count). The jobs count
        against the queue limit like uploads (503 or 422).
      parameters:
        - $ref: '#/components/parameters/Serial'
        - name: outdated
          in: query
          description: Only the runs an older analysis method produced.
          schema:
            type: boolean
            default: false
        - name: frame_s
          in: query
          description: Frame length, s (positive; at least 64 samples and at most the run).
          schema:
            type: number
            exclusiveMinimum: 0
        - name: step_s
          in: query
          description: Step between frame starts, s (at least one sample period; default frame_s, i.e. no overlap).
          schema:
            type: number
            exclusiveMinimum: 0
        - name: taus
          in: query
          description: 'Averaging times: `octave`, `decade`, `log:N` (N per decade, 1 to 1000) or a comma-separated list of seconds such as `0.1,1,10`.'
          schema:
            type: string
            pattern: '^(octave|decade|log:([1-9][0-9]{0,2}|1000)|[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?(,[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?)*)$'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '202':
          description: The jobs are queued.
          headers:
            Location:
              description: The batch to poll.
              schema:
                type: string
                pattern: '^/v1/batches/[1-9][0-9]*$'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReanalyzeAccepted'
        '200':
          description: No run needed analysing again.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/NothingToReanalyze'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '422':
          $ref: '#/components/responses/BadData'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/reanalyze-outdated:
    post:
      tags: [gyros]
      operationId: reanalyzeOutdated
      summary: Analyse again every run an older method produced
      description: |
        Every stored result says which analysis method produced it. This
        queues one job per run, of any gyro, whose stored analysis an older
        method than this server's produced and that no job is analysing
        again, all in one batch, so that no coefficient history mixes
        methods. Takes no body; the frame parameters are those of
        `/v1/gyros/{serial}/reanalyze`. When every run is current, the
        answer is 200 with no batch.
      parameters:
        - name: frame_s
          in: query
          description: Frame length, s (positive; at least 64 samples and at most the run).
          schema:
            type: number
            exclusiveMinimum: 0
        - name: step_s
          in: query
          description: Step between frame starts, s (at least one sample period; default frame_s, i.e. no overlap).
          schema:
            type: number
            exclusiveMinimum: 0
        - name: taus
          in: query
          description: 'Averaging times: `octave`, `decade`, `log:N` (N per decade, 1 to 1000) or a comma-separated list of seconds such as `0.1,1,10`.'
          schema:
            type: string
            pattern: '^(octave|decade|log:([1-9][0-9]{0,2}|1000)|[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?(,[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?)*)$'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '202':
          description: The jobs are queued.
          headers:
            Location:
              description: The batch to poll.
              schema:
                type: string
                pattern: '^/v1/batches/[1-9][0-9]*$'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReanalyzeAccepted'
        '200':
          description: No run needed analysing again.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/NothingToReanalyze'
        '400':
          $ref: '#/components/responses/BadParameter'
        '422':
          $ref: '#/components/responses/BadData'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'
  /v1/runs/{id}:
    get:
      tags: [runs]
      operationId: getRun
      summary: One run with its latest job
      parameters:
        - $ref: '#/components/parameters/RunId'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The run.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunDetail'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'
    delete:
      tags: [runs]
      operationId: deleteRun
      summary: Delete a run
      description: Deletes the run with its samples, frames and jobs, and recomputes the gyro's cached forecasts.
      parameters:
        - $ref: '#/components/parameters/RunId'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: Deleted.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunDeleted'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/runs/{id}/analysis:
    get:
      tags: [runs]
      operationId: getRunAnalysis
      summary: The analysis of a run
      description: |
        The analysis JSON of the run's last successful job, exactly as
        `gyrocast analyze` prints it.

        **CSV**: send `Accept: text/csv` to download this as CSV. CSV is
        chosen when `text/csv` (or `text/*`) is acceptable with a higher q
        than `application/json`, or the same q when JSON is reached only
        through a wildcard; anything else, including `*/*` and an `Accept`
        nothing satisfies, answers JSON (never 406).
      parameters:
        - $ref: '#/components/parameters/RunId'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The analysis.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/AnalysisReport'
            text/csv:
              schema:
                type: string
                description: |
                  RFC 4180 CSV, CRLF line ends: one row per frame and axis, with the
                  header `axis,frame,start_s,end_s,t,Q_arcsec,N_deg_per_sqrt_h,B_deg_per_h,K_deg_per_h_per_sqrt_h,R_deg_per_h2`;
                  `t` is the frame centre (RFC 3339), as in the coefficient history. An
                  empty coefficient is a null one.
          headers:
            Content-Disposition:
              description: 'CSV answers only: `attachment; filename="..."` with a file name of letters, digits, `.`, `_` and `-`.'
              schema:
                type: string
            Vary:
              description: Always `accept`; JSON and CSV are two representations of one resource.
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          description: No such run, or no job of it has succeeded yet.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/ProblemNotFound'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/jobs:
    get:
      tags: [jobs]
      operationId: listJobs
      summary: Jobs, newest first
      parameters:
        - name: status
          in: query
          schema:
            $ref: '#/components/schemas/JobStatus'
        - name: serial
          in: query
          description: Only jobs of runs of this gyro.
          schema:
            $ref: '#/components/schemas/SerialString'
        - name: limit
          in: query
          description: Page size.
          schema:
            type: integer
            minimum: 1
            maximum: 1000
            default: 100
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page (only jobs with a smaller id).
          schema:
            type: integer
            format: int64
            minimum: 1
            maximum: 9223372036854775807
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: One page of jobs.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
        '400':
          $ref: '#/components/responses/BadParameter'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/jobs/{id}:
    get:
      tags: [jobs]
      operationId: getJob
      summary: One job
      parameters:
        - $ref: '#/components/parameters/JobId'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The job.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/jobs/{id}/cancel:
    post:
      tags: [jobs]
      operationId: cancelJob
      summary: Cancel a job
      description: |
        Cancels a queued or running job (a running analysis stops at its next
        heartbeat and its result is discarded). A job that is already final
        answers 409 and is left as it is. Answers with the job as it now is.
        Takes no body.
      parameters:
        - $ref: '#/components/parameters/JobId'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The job after the request.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          $ref: '#/components/responses/InsufficientStorage'

  /v1/batches/{id}:
    get:
      tags: [jobs]
      operationId: getBatch
      summary: The jobs of one batch and their summed progress
      parameters:
        - $ref: '#/components/parameters/BatchId'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The batch.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Batch'
        '400':
          $ref: '#/components/responses/BadParameter'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/fleet:
    get:
      tags: [fleet]
      operationId: fleet
      summary: Every gyro and axis ranked by forecast risk
      description: |
        One row per gyro and axis from the forecast cache. With a
        `threshold`: first by the probability of exceeding it within
        `horizon` frames (`p_exceed`), then by the first forecast step that
        reaches it; then by how far the forecast at `horizon` rises
        relative to the threshold (or, without one, to the latest value).

        **CSV**: send `Accept: text/csv` to download this as CSV. CSV is
        chosen when `text/csv` (or `text/*`) is acceptable with a higher q
        than `application/json`, or the same q when JSON is reached only
        through a wildcard; anything else, including `*/*` and an `Accept`
        nothing satisfies, answers JSON (never 406).
      parameters:
        - $ref: '#/components/parameters/Coef'
        - name: axis
          in: query
          description: Only this axis (default every axis).
          schema:
            type: string
            minLength: 1
        - name: horizon
          in: query
          description: Forecast steps (frames) ahead to rank on; the cache holds 120.
          schema:
            type: integer
            minimum: 1
            maximum: 120
            default: 30
        - name: threshold
          in: query
          description: Limit of the coefficient, in its unit (see `unit` in the answer).
          schema:
            type: number
        - $ref: '#/components/parameters/CachedModel'
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '200':
          description: The ranking.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Fleet'
            text/csv:
              schema:
                type: string
                description: |
                  RFC 4180 CSV, CRLF line ends: the header
                  `serial,axis,latest_<unit>,forecast_at_horizon_<unit>,grade,trend_a,first_step_over_threshold,risk,p_exceed,chosen_model`
                  (unit as in `value_<unit>` of the history), then one row per ranked
                  row, riskiest first; an absent value is an empty field.
          headers:
            Content-Disposition:
              description: 'CSV answers only: `attachment; filename="..."` with a file name of letters, digits, `.`, `_` and `-`.'
              schema:
                type: string
            Vary:
              description: Always `accept`; JSON and CSV are two representations of one resource.
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadParameter'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/runs/{id}/allan.csv:
    get:
      tags: [runs]
      operationId: runAllanTable
      summary: Allan table of a run, as CSV
      description: |
        The whole-run overlapping Allan deviation of every axis (or of
        `axis`) as Stable32 shows it, one row per tau: the same table as
        `gyrocast analyze --curve-csv FILE`.
      parameters:
        - $ref: '#/components/parameters/RunId'
        - name: axis
          in: query
          description: Axis (default every axis).
          schema: {type: string, minLength: 1}
      responses:
        '200':
          description: The table.
          content:
            text/csv:
              schema:
                type: string
                description: |
                  RFC 4180 CSV, CRLF line ends: a header row
                  `axis,tau_s,m,n,alpha,edf,adev_deg_h,adev_lo_deg_h,adev_hi_deg_h`
                  (tau in s, averaging factor m, number of terms n, noise
                  type alpha of the band, its EDF, the deviation and its
                  68.3 % bounds in deg/h), then one row per tau and axis.
                  Numbers are written with shortest round-trip precision.
          headers:
            Content-Disposition:
              description: '`attachment; filename="run-<id>-allan.csv"`.'
              schema: {type: string}
            Vary:
              description: Always `accept`.
              schema: {type: string}
        '400':
          $ref: '#/components/responses/BadParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/runs/{id}/imu.yaml:
    get:
      tags: [runs]
      operationId: runKalibrYaml
      summary: Kalibr imu.yaml of a run
      description: |
        The run's gyro noise terms as Kalibr's `imu.yaml`, the same file as
        `gyrocast export kalibr RUN`: `gyroscope_noise_density` (rad/s/sqrt(Hz))
        is the IEEE Std 952 angle random walk N (deg/sqrt(h)) x (pi/180) / 60;
        `gyroscope_random_walk` (rad/s^2/sqrt(Hz)) is the rate random walk K
        (deg/h/sqrt(h)) x (pi/180) / 3600^1.5, not the bias instability B.
        Each is the largest over the axes; a term the run does not resolve
        is replaced by the upper bound the measured Allan curve allows, and
        a comment says so. `update_rate` is the sample rate (Hz); `rostopic`
        is `topic`. Comments say which term and conversion each value is.
        Gyro-only runs carry no accelerometer keys (a comment says so).
      parameters:
        - $ref: '#/components/parameters/RunId'
        - name: topic
          in: query
          description: The ROS topic written as `rostopic` (default `/imu0`).
          schema: {type: string, minLength: 1, maxLength: 256, pattern: '^[A-Za-z/~][A-Za-z0-9_/~]*$'}
      responses:
        '200':
          description: The file (shown here as the document it parses to).
          content:
            application/yaml:
              schema:
                type: object
                required: [rostopic, update_rate]
                properties:
                  gyroscope_noise_density:
                    type: number
                    exclusiveMinimum: 0
                    description: rad/s/sqrt(Hz), from N.
                  gyroscope_random_walk:
                    type: number
                    exclusiveMinimum: 0
                    description: rad/s^2/sqrt(Hz), from K.
                  rostopic: {type: string}
                  update_rate:
                    type: number
                    exclusiveMinimum: 0
                    description: Hz.
          headers:
            Content-Disposition:
              description: '`attachment; filename="run-<id>-imu.yaml"`.'
              schema: {type: string}
        '400':
          $ref: '#/components/responses/BadParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '422':
          $ref: '#/components/responses/BadData'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/runs/{id}/allan.svg:
    get:
      tags: [charts]
      operationId: runAllanChart
      summary: Allan deviation chart of a run
      description: Log-log overlapping Allan deviation (deg/h over tau in s) of the whole run with its 68.3 % band, the fitted IEEE 952 model, its term asymptotes labelled with their values and units, and the slope read-off points.
      parameters:
        - $ref: '#/components/parameters/RunId'
        - name: axis
          in: query
          description: Axis (default the first).
          schema: {type: string, minLength: 1}
        - name: width
          in: query
          description: Width, px (default 800).
          schema: {type: integer, minimum: 400, maximum: 4000}
        - name: height
          in: query
          description: Height, px (default 500).
          schema: {type: integer, minimum: 300, maximum: 4000}
      responses:
        '200':
          description: The chart, SVG 1.1 (readable at 800x500 and on dark backgrounds; every label carries its unit).
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/runs/{id}/frames.svg:
    get:
      tags: [charts]
      operationId: runFramesChart
      summary: Per-frame coefficient chart of a run
      description: 'The dynamic Allan view, one coefficient of every frame against time since the start of the run (s), one line per axis (or only `axis`).'
      parameters:
        - $ref: '#/components/parameters/RunId'
        - name: axis
          in: query
          description: Only this axis (default every axis).
          schema: {type: string, minLength: 1}
        - $ref: '#/components/parameters/Coef'
        - name: width
          in: query
          description: Width, px (default 800).
          schema: {type: integer, minimum: 400, maximum: 4000}
        - name: height
          in: query
          description: Height, px (default 500).
          schema: {type: integer, minimum: 300, maximum: 4000}
      responses:
        '200':
          description: The chart, SVG 1.1 (readable at 800x500 and on dark backgrounds; every label carries its unit).
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/gyros/{serial}/forecast.svg:
    get:
      tags: [charts]
      operationId: forecastChart
      summary: Forecast chart of one coefficient's history
      description: The history, the improved model's smoothed series, the fitted values and the forecast, with the holdout shaded; C, P and the grade in the legend. Takes the parameters of the forecast route.
      parameters:
        - $ref: '#/components/parameters/Serial'
        - $ref: '#/components/parameters/Axis'
        - $ref: '#/components/parameters/Coef'
        - $ref: '#/components/parameters/Model'
        - $ref: '#/components/parameters/Threshold'
        - name: horizon
          in: query
          description: Forecast steps (frames) after the last point.
          schema: {type: integer, minimum: 0, maximum: 1000, default: 30}
        - name: holdout
          in: query
          description: Last points held out for validation (0, or 2 up to the history length - 4; else 422).
          schema:
            type: integer
            minimum: 0
            maximum: 100000
            not:
              const: 1
            default: 0
        - name: last
          in: query
          description: Use only the last this many points of the history.
          schema: {type: integer, minimum: 4, maximum: 1000000}
        - name: width
          in: query
          description: Width, px (default 800).
          schema: {type: integer, minimum: 400, maximum: 4000}
        - name: height
          in: query
          description: Height, px (default 500).
          schema: {type: integer, minimum: 300, maximum: 4000}
      responses:
        '200':
          description: The chart, SVG 1.1 (readable at 800x500 and on dark backgrounds; every label carries its unit).
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '500':
          $ref: '#/components/responses/Internal'
        '503':
          $ref: '#/components/responses/Unavailable'
        '422':
          $ref: '#/components/responses/BadData'

components:
  securitySchemes:
    bearerKey:
      type: http
      scheme: bearer
      description: |
        An API key made with `gyrocast keys create --role read|write|admin`
        and sent as `Authorization: Bearer gyc_<id>_<secret>`. Roles nest:
        read may GET; write may also upload, cancel and reanalyze; admin may
        also delete. Keys are required once any key exists (revoked ones
        included), and always when the server listens beyond loopback;
        `/healthz`, `/readyz` and `/openapi.yaml` are always open.

  parameters:
    Serial:
      name: serial
      in: path
      required: true
      description: Gyro serial number.
      schema:
        $ref: '#/components/schemas/SerialString'
    RunId:
      name: id
      in: path
      required: true
      description: Run id (positive integer).
      schema:
        $ref: '#/components/schemas/Id'
    JobId:
      name: id
      in: path
      required: true
      description: Job id (positive integer).
      schema:
        $ref: '#/components/schemas/Id'
    BatchId:
      name: id
      in: path
      required: true
      description: Batch id (positive integer).
      schema:
        $ref: '#/components/schemas/Id'
    Axis:
      name: axis
      in: query
      description: Axis name (a CSV column name, or x, y, z... for binary input); default the gyro's first axis in name order. An axis the gyro has no frames of is 404.
      schema:
        type: string
        minLength: 1
    Coef:
      name: coef
      in: query
      description: 'IEEE 952 coefficient (case-insensitive): Q quantization (arcsec), N angle random walk (deg/sqrt(h)), B bias instability (deg/h), K rate random walk (deg/h/sqrt(h)), R rate ramp (deg/h^2).'
      schema:
        $ref: '#/components/schemas/Term'
    Model:
      name: model
      in: query
      description: Forecasting model.
      schema:
        $ref: '#/components/schemas/Model'
    CachedModel:
      name: model
      in: query
      description: 'Model of the cached forecasts: auto (the one the history supports best, as model=auto of a forecast), the classic or the improved GM(1,1).'
      schema:
        $ref: '#/components/schemas/CachedModel'
    Threshold:
      name: threshold
      in: query
      description: Report the probability that the coefficient exceeds this value (coefficient unit) within the horizon, and its first crossing.
      schema:
        type: number

  headers:
    RetryAfter:
      description: Seconds to wait before retrying.
      schema:
        type: integer
        minimum: 0

  responses:
    BadParameter:
      description: A path or query parameter (or the Idempotency-Key header) is missing, unknown, repeated or malformed; `detail` names it.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemBadParameter'
    NotFound:
      description: No such resource.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemNotFound'
    Conflict:
      description: The resource is not in a state that allows the request (e.g. the job has finished).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemConflict'
    PayloadTooLarge:
      description: The body exceeds the server's limit (bytes); nothing was stored.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemTooLarge'
    UnsupportedMediaType:
      description: The body's content type is none of text/csv, application/octet-stream, multipart/form-data (`/problems/unsupported-media-type`), or its Content-Encoding is none of gzip, zstd, identity (`/problems/unsupported-encoding`).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemUnsupportedMediaType'
    BadData:
      description: The body parsed but cannot be analysed (not a number, too short for one frame, too few points to forecast...); `detail` names the line, column or part.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemBadData'
    Unavailable:
      description: The queue is full or the database cannot be used right now; nothing was stored. Retry after `Retry-After` seconds.
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemUnavailable'
    InsufficientStorage:
      description: The server's disk is full; nothing was stored.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemInsufficientStorage'
    Unauthorized:
      description: No key, or a key that is malformed, unknown or revoked.
      headers:
        WWW-Authenticate:
          description: '`Bearer realm="gyrocast"`'
          schema:
            type: string
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemUnauthorized'
    Forbidden:
      description: The key's role does not allow this request (`/problems/forbidden`; `detail` names the role needed), or a cross-site request was refused (`/problems/cross-site`).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemForbidden'
    RequestTimeout:
      description: The request took longer than the server allows (30 s by default; uploads 600 s), or an upload's body paused longer than the idle limit (30 s); nothing was stored.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemRequestTimeout'
    Internal:
      description: The server failed; the error was logged (no internals are shown).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/ProblemInternal'

  schemas:
    # ---------------------------------------------------------------- problems
    Problem:
      type: object
      description: RFC 9457 problem details.
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          format: uri-reference
          pattern: '^/problems/[a-z-]+$'
          description: Relative URI naming the kind of problem.
        title:
          type: string
          description: Short human-readable summary of the kind of problem.
        status:
          type: integer
          minimum: 400
          maximum: 599
          description: The HTTP status code.
        detail:
          type: string
          description: What went wrong in this occurrence.
    ProblemBadParameter:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/bad-parameter}
            title: {const: Bad parameter}
            status: {const: 400}
            detail: {pattern: '^parameter '}
    ProblemNotFound:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/not-found}
            status: {const: 404}
    ProblemConflict:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/conflict}
            status: {const: 409}
    ProblemTooLarge:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/too-large}
            status: {const: 413}
    ProblemUnsupportedMediaType:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {enum: [/problems/unsupported-media-type, /problems/unsupported-encoding]}
            status: {const: 415}
    ProblemBadData:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/bad-data}
            status: {const: 422}
    ProblemUnavailable:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/unavailable}
            status: {const: 503}
    ProblemInsufficientStorage:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/insufficient-storage}
            status: {const: 507}
    ProblemUnauthorized:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/unauthorized}
            status: {const: 401}
    ProblemForbidden:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {enum: [/problems/forbidden, /problems/cross-site]}
            status: {const: 403}
    ProblemRequestTimeout:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/request-timeout}
            status: {const: 408}
    ProblemInternal:
      allOf:
        - $ref: '#/components/schemas/Problem'
        - properties:
            type: {const: /problems/internal}
            status: {const: 500}

    # ------------------------------------------------------------------ basics
    Id:
      type: integer
      format: int64
      minimum: 1
      maximum: 9223372036854775807
    SerialString:
      type: string
      pattern: '^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$'
      description: 'A letter or digit, then up to 63 letters, digits, ".", "_" or "-".'
    Time:
      type: string
      format: date-time
      description: RFC 3339 time, UTC.
    NullableTime:
      type: [string, 'null']
      format: date-time
      description: RFC 3339 time, UTC, or null.
    NullableNumber:
      type: [number, 'null']
      description: A number; null where it is not finite (NaN or infinite).
    InputKind:
      type: string
      enum: [rate, increment, angle]
    Unit:
      type: string
      enum: [deg/s, deg/h, rad/s, arcsec, deg, rad, urad]
    Format:
      type: string
      enum: [csv, f64le, f32le, i32le, mcap, bag]
    Term:
      type: string
      enum: [Q, N, B, K, R]
      default: N
    TermUnit:
      type: string
      enum: [arcsec, deg/sqrt(h), deg/h, deg/h/sqrt(h), deg/h^2]
      description: 'The unit of a coefficient: Q arcsec, N deg/sqrt(h), B deg/h, K deg/h/sqrt(h), R deg/h^2.'
    Model:
      type: string
      description: 'classic: GM(1,1) (paper eqs. 1-9); improved: paper section 3.2; linear: least-squares line; mean: training mean; last: last value held; shift: one change in level, the mean after it held; auto: the one of mean, linear, shift, classic and improved with the smallest Bayesian information criterion, chi2 from the points'' standard errors (the simplest on a tie).'
      enum: [classic, improved, linear, mean, last, shift, auto]
      default: classic
    ChosenModel:
      type: string
      enum: [classic, improved, linear, mean, last, shift]
    CachedModel:
      type: string
      enum: [auto, classic, improved]
      default: auto
    Band:
      type: object
      required: [lo, hi]
      properties:
        lo: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}, description: Lower bounds, coefficient unit.}
        hi: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}, description: Upper bounds, coefficient unit.}
      additionalProperties: false
    PredictionIntervals:
      type: object
      description: 80 % and 95 % prediction intervals of the true coefficient (a residual block bootstrap for parameter uncertainty plus the model's structural misfit beyond the points' standard errors), one entry per forecast step.
      required: ['80', '95']
      properties:
        '80': {$ref: '#/components/schemas/Band'}
        '95': {$ref: '#/components/schemas/Band'}
      additionalProperties: false
    JobStatus:
      type: string
      enum: [queued, running, succeeded, failed, canceled]
    Grade:
      type: integer
      minimum: 1
      maximum: 4
      description: Accuracy grade of a grey model (1 good, 2 qualified, 3 barely qualified, 4 unqualified).

    # --------------------------------------------------------------- ops
    Healthz:
      type: object
      required: [status]
      properties:
        status: {const: ok}
      additionalProperties: false
    Readyz:
      type: object
      required: [status]
      properties:
        status: {const: ready}
      additionalProperties: false

    # ------------------------------------------------------------ coefficients
    Coefficients:
      type: object
      description: IEEE Std 952 coefficients in practical units; null for a term the data do not resolve (the analysis says why in `unresolved` and `warnings`), never 0.
      required: [Q, N, B, K, R]
      properties:
        Q: {$ref: '#/components/schemas/NullableNumber', description: 'Quantization noise, arcsec.'}
        N: {$ref: '#/components/schemas/NullableNumber', description: 'Angle random walk, deg/sqrt(h).'}
        B: {$ref: '#/components/schemas/NullableNumber', description: 'Bias instability, deg/h.'}
        K: {$ref: '#/components/schemas/NullableNumber', description: 'Rate random walk, deg/h/sqrt(h).'}
        R: {$ref: '#/components/schemas/NullableNumber', description: 'Rate ramp, deg/h^2.'}
      additionalProperties: false
    Intervals:
      type: object
      description: 68.3 % intervals [low, high] of the resolved terms, in each term's unit (Q arcsec, N deg/sqrt(h), B deg/h, K deg/h/sqrt(h), R deg/h^2). An unresolved term has none.
      properties:
        Q: {$ref: '#/components/schemas/Interval'}
        N: {$ref: '#/components/schemas/Interval'}
        B: {$ref: '#/components/schemas/Interval'}
        K: {$ref: '#/components/schemas/Interval'}
        R: {$ref: '#/components/schemas/Interval'}
      additionalProperties: false
    Interval:
      type: array
      items: {type: number, minimum: 0}
      minItems: 2
      maxItems: 2
    Unresolved:
      type: object
      description: 'Why each requested term is not resolved, e.g. "B not resolved: it is not significant over 0.002 to 10 s ...".'
      properties:
        Q: {type: string}
        N: {type: string}
        B: {type: string}
        K: {type: string}
        R: {type: string}
      additionalProperties: false
    NullableCoefficients:
      type: object
      description: One-sigma standard errors of the coefficients, same units; null for terms that are not resolved.
      required: [Q, N, B, K, R]
      properties:
        Q: {$ref: '#/components/schemas/NullableNumber', description: 'arcsec'}
        N: {$ref: '#/components/schemas/NullableNumber', description: 'deg/sqrt(h)'}
        B: {$ref: '#/components/schemas/NullableNumber', description: 'deg/h'}
        K: {$ref: '#/components/schemas/NullableNumber', description: 'deg/h/sqrt(h)'}
        R: {$ref: '#/components/schemas/NullableNumber', description: 'deg/h^2'}
      additionalProperties: false
    CoefficientUnits:
      type: object
      required: [Q, N, B, K, R]
      properties:
        Q: {const: arcsec}
        N: {const: deg/sqrt(h)}
        B: {const: deg/h}
        K: {const: deg/h/sqrt(h)}
        R: {const: deg/h^2}
      additionalProperties: false

    # -------------------------------------------------------------------- jobs
    JobParams:
      type: object
      description: Analysis parameters of a job.
      required: [frame_s]
      properties:
        frame_s: {type: number, exclusiveMinimum: 0, description: 'Frame length, s.'}
        step_s: {type: number, exclusiveMinimum: 0, description: 'Step between frame starts, s (absent: frame_s).'}
        taus: {type: string, description: 'Averaging-time specification (absent: the default).'}
    JobError:
      type: object
      description: Why the job failed (or why its last attempt failed, while it is queued again).
      required: [detail]
      properties:
        type:
          type: string
          description: 'Kind of failure: analysis, bad_params, run_missing, corrupt, internal, storage, lease_expired, interrupted.'
        title: {type: string}
        detail: {type: string}
    Job:
      type: object
      required: [id, run_id, serial, batch_id, status, progress, attempts, max_attempts, params, error, created_at, started_at, finished_at]
      properties:
        id: {$ref: '#/components/schemas/Id'}
        run_id: {$ref: '#/components/schemas/Id'}
        serial: {$ref: '#/components/schemas/SerialString'}
        batch_id:
          type: [integer, 'null']
          minimum: 1
          description: The batch the job belongs to, if any.
        status: {$ref: '#/components/schemas/JobStatus'}
        progress:
          type: number
          minimum: 0
          maximum: 1
          description: Fraction done (0 to 1).
        attempts: {type: integer, minimum: 0}
        max_attempts: {type: integer, minimum: 1}
        params:
          anyOf:
            - $ref: '#/components/schemas/JobParams'
            - type: 'null'
        error:
          anyOf:
            - $ref: '#/components/schemas/JobError'
            - type: 'null'
        created_at: {$ref: '#/components/schemas/Time'}
        started_at: {$ref: '#/components/schemas/NullableTime'}
        finished_at: {$ref: '#/components/schemas/NullableTime'}
        callback:
          description: The job's LIMS webhook (only in `GET /v1/jobs/{id}`); null when the upload gave no `callback_url`.
          anyOf:
            - $ref: '#/components/schemas/Callback'
            - type: 'null'
      additionalProperties: false
    Callback:
      type: object
      description: |
        A job's webhook. Every key sees where it goes (`origin`), its state
        and per attempt the time and `class`; the operator (an admin key,
        or anyone when the server runs without keys on loopback) also sees
        the whole `url` and each attempt's HTTP status, error text and
        duration (`detail: full`). Other keys get `detail: summary`, so
        that the outcome of a delivery cannot be used to probe a network
        and a token in the URL's path or query is not shown.
      required: [origin, state, delivery_id, attempt_count, detail, attempts]
      properties:
        url:
          type: string
          maxLength: 2000
          description: The callback URL as given (`detail` full only).
        origin:
          type: string
          description: '`scheme://host[:port]` of the callback URL.'
        state:
          type: string
          enum: [pending, delivered, failed]
          description: pending until a 2xx answer (also while the job runs); failed after the last attempt, or at once when the webhook policy refuses the target.
        delivery_id:
          type: [string, 'null']
          description: The `X-Gyrocast-Delivery` header, the same on every retry; null until the job ends.
        attempt_count: {type: integer, minimum: 0}
        detail:
          type: string
          enum: [full, summary]
          description: full for the operator; summary for read and write keys.
        attempts:
          type: array
          items: {$ref: '#/components/schemas/DeliveryAttempt'}
      additionalProperties: false
    DeliveryAttempt:
      type: object
      required: [at, class]
      properties:
        at: {$ref: '#/components/schemas/Time'}
        class:
          type: string
          enum: [1xx, 2xx, 3xx, 4xx, 5xx, timeout, connect, refused-by-policy, error]
          description: |
            How the attempt ended: the class of the receiver's HTTP status
            (only 2xx counts as delivered); `timeout` (no answer within
            `--webhook-timeout-s`); `connect` (no connection: refused,
            unreachable, name not resolved, TLS certificate not trusted);
            `refused-by-policy` (the webhook policy refused the target: the
            delivery fails without retries); `error` (anything else).
        status:
          type: [integer, 'null']
          minimum: 100
          maximum: 599
          description: The receiver's HTTP status; null when no answer came (`detail` full only).
        error:
          type: [string, 'null']
          description: Why the attempt did not count as delivered (`detail` full only).
        duration_ms:
          type: integer
          minimum: 0
          description: How long the attempt took, ms (`detail` full only).
      additionalProperties: false
    JobList:
      type: object
      required: [jobs, next_cursor]
      properties:
        jobs:
          type: array
          items: {$ref: '#/components/schemas/Job'}
        next_cursor:
          type: [integer, 'null']
          format: int64
          minimum: 1
          description: Pass as `cursor` for the next page; null on a page shorter than `limit`.
      additionalProperties: false
    Batch:
      type: object
      required: [id, created_at, status, progress, counts, jobs]
      properties:
        id: {$ref: '#/components/schemas/Id'}
        created_at: {$ref: '#/components/schemas/Time'}
        status:
          type: string
          enum: [queued, running, succeeded, finished_with_errors]
          description: queued while every job is; succeeded or finished_with_errors once every job is final.
        progress:
          type: number
          minimum: 0
          maximum: 1
          description: Mean progress of the jobs (final ones count 1).
        counts:
          type: object
          description: Jobs per status.
          required: [queued, running, succeeded, failed, canceled]
          properties:
            queued: {type: integer, minimum: 0}
            running: {type: integer, minimum: 0}
            succeeded: {type: integer, minimum: 0}
            failed: {type: integer, minimum: 0}
            canceled: {type: integer, minimum: 0}
          additionalProperties: false
        jobs:
          type: array
          items: {$ref: '#/components/schemas/Job'}
      additionalProperties: false
    BatchRef:
      type: object
      required: [id]
      properties:
        id: {$ref: '#/components/schemas/Id'}
      additionalProperties: false

    # -------------------------------------------------------------------- runs
    Run:
      type: object
      required: [id, serial, label, sample_rate_hz, n_samples, duration_s, axes, input, unit, format, scale, frame_s, method_version, outdated, sha256, body_bytes, started_at, created_at, analysed, units]
      properties:
        id: {$ref: '#/components/schemas/Id'}
        serial: {$ref: '#/components/schemas/SerialString'}
        label: {type: [string, 'null'], maxLength: 200}
        sample_rate_hz: {type: number, exclusiveMinimum: 0, description: 'Sample rate, Hz.'}
        n_samples: {type: integer, minimum: 1, description: Samples per axis.}
        duration_s: {type: number, description: 'n_samples / sample_rate_hz, s.'}
        axes:
          type: array
          minItems: 1
          items: {type: string}
          description: Axis names.
        input: {$ref: '#/components/schemas/InputKind'}
        unit: {$ref: '#/components/schemas/Unit'}
        format: {$ref: '#/components/schemas/Format'}
        scale: {type: number, description: Factor applied to the samples on upload.}
        frame_s: {type: number, exclusiveMinimum: 0, description: 'Frame length of the upload''s analysis, s.'}
        method_version:
          type: [integer, 'null']
          minimum: 1
          description: Version of the analysis method that produced the stored analysis; null before the first.
        outdated:
          type: boolean
          description: True when an older analysis method than this server's produced the stored analysis; `POST /v1/reanalyze-outdated` analyses it again.
        sha256:
          type: string
          pattern: '^[0-9a-f]{64}$'
          description: SHA-256 of the body and the parameters that change what is stored (the deduplication key).
        body_bytes: {type: integer, minimum: 1, description: 'Size of the uploaded body, bytes.'}
        started_at: {$ref: '#/components/schemas/Time'}
        created_at: {$ref: '#/components/schemas/Time'}
        analysed: {type: boolean, description: True once a job of the run has succeeded.}
        units:
          type: object
          required: [sample_rate_hz, duration_s, frame_s, body_bytes]
          properties:
            sample_rate_hz: {const: Hz}
            duration_s: {const: s}
            frame_s: {const: s}
            body_bytes: {const: bytes}
          additionalProperties: false
    RunDetail:
      allOf:
        - $ref: '#/components/schemas/Run'
        - type: object
          required: [job]
          properties:
            job:
              description: The run's latest job.
              anyOf:
                - $ref: '#/components/schemas/Job'
                - type: 'null'
    RunDeleted:
      type: object
      required: [deleted]
      properties:
        deleted:
          type: object
          required: [run_id, serial]
          properties:
            run_id: {$ref: '#/components/schemas/Id'}
            serial: {$ref: '#/components/schemas/SerialString'}
          additionalProperties: false
      additionalProperties: false
    UploadCreated:
      type: object
      required: [run, job]
      properties:
        run: {$ref: '#/components/schemas/Run'}
        job: {$ref: '#/components/schemas/Job'}
      additionalProperties: false
    UploadExisting:
      type: object
      required: [run, job]
      properties:
        run: {$ref: '#/components/schemas/Run'}
        job:
          description: The stored run's latest job.
          anyOf:
            - $ref: '#/components/schemas/Job'
            - type: 'null'
      additionalProperties: false
    UploadBatchAccepted:
      type: object
      description: A multipart upload, or one that `gaps=split` cut into stretches. `runs` has one run per part or stretch (new or already stored); `jobs` the new jobs and the latest jobs of runs stored before.
      required: [batch, runs, jobs]
      properties:
        batch:
          type: object
          required: [id]
          properties:
            id:
              type: [integer, 'null']
              minimum: 1
          additionalProperties: false
        runs:
          type: array
          items: {$ref: '#/components/schemas/Run'}
        jobs:
          type: array
          items: {$ref: '#/components/schemas/Job'}
        dropped:
          type: array
          description: With `gaps=split`, the gap-free stretches left out for being shorter than one frame.
          items:
            type: object
            required: [part, offset_s, n_samples]
            properties:
              part:
                type: [integer, 'null']
                minimum: 1
                description: The multipart part (null for a single recording).
              offset_s:
                type: number
                description: Start of the stretch, s after the recording's first sample.
              n_samples: {type: integer, minimum: 0}
            additionalProperties: false
      additionalProperties: false
    NothingToReanalyze:
      type: object
      required: [batch, jobs]
      properties:
        batch: {type: 'null'}
        jobs: {type: array, maxItems: 0}
      additionalProperties: false
    ReanalyzeAccepted:
      type: object
      required: [batch, jobs]
      properties:
        batch: {$ref: '#/components/schemas/BatchRef'}
        jobs:
          type: array
          items: {$ref: '#/components/schemas/Job'}
      additionalProperties: false

    # ------------------------------------------------------------------- gyros
    GyroSummary:
      type: object
      required: [serial, runs, created_at, last_run_started_at]
      properties:
        serial: {$ref: '#/components/schemas/SerialString'}
        runs: {type: integer, minimum: 0, description: Number of stored runs.}
        created_at: {$ref: '#/components/schemas/Time'}
        last_run_started_at: {$ref: '#/components/schemas/NullableTime'}
    GyroList:
      type: object
      required: [gyros]
      properties:
        gyros:
          type: array
          items:
            allOf:
              - $ref: '#/components/schemas/GyroSummary'
            unevaluatedProperties: false
      additionalProperties: false
    CachedForecast:
      type: object
      description: A cached forecast of one coefficient by one model.
      required: [grade, a, at_horizon, horizon]
      properties:
        grade:
          type: [integer, 'null']
          minimum: 1
          maximum: 4
          description: Posterior-variance grade of the in-sample fit (1 best, 4 worst).
        a:
          type: [number, 'null']
          description: 'GM(1,1) development coefficient (negative means growing), 1/step; null when the model is no GM(1,1) (auto choosing the line, the mean or a level shift).'
        at_horizon:
          type: [number, 'null']
          description: Forecast `horizon` frames ahead, in the coefficient's unit.
        horizon: {type: integer, minimum: 1, description: Steps (frames) ahead of `at_horizon`.}
      additionalProperties: false
    GyroAxis:
      type: object
      required: [axis, t, run_frame, coefficients, forecasts]
      properties:
        axis: {type: string}
        t:
          $ref: '#/components/schemas/Time'
          description: Centre time of the latest frame.
        run_frame: {type: integer, minimum: 0, description: Index of that frame within its run.}
        coefficients: {$ref: '#/components/schemas/Coefficients'}
        forecasts:
          type: object
          description: Per coefficient, the cached forecasts by model (auto, classic, improved); a model the history did not allow is absent.
          required: [Q, N, B, K, R]
          additionalProperties: false
          properties:
            Q: {$ref: '#/components/schemas/ForecastsByModel'}
            N: {$ref: '#/components/schemas/ForecastsByModel'}
            B: {$ref: '#/components/schemas/ForecastsByModel'}
            K: {$ref: '#/components/schemas/ForecastsByModel'}
            R: {$ref: '#/components/schemas/ForecastsByModel'}
      additionalProperties: false
    ForecastsByModel:
      type: object
      properties:
        auto: {$ref: '#/components/schemas/CachedForecast'}
        classic: {$ref: '#/components/schemas/CachedForecast'}
        improved: {$ref: '#/components/schemas/CachedForecast'}
      additionalProperties: false
    GyroDetail:
      allOf:
        - $ref: '#/components/schemas/GyroSummary'
        - type: object
          required: [axes, units]
          properties:
            axes:
              type: array
              items: {$ref: '#/components/schemas/GyroAxis'}
            units: {$ref: '#/components/schemas/CoefficientUnits'}
      unevaluatedProperties: false
    HistoryPoint:
      type: object
      required: [t, value, std_error, run_id, frame, method_version]
      properties:
        t:
          $ref: '#/components/schemas/Time'
          description: Centre time of the frame.
        value: {type: number, description: "The coefficient, in the answer's `unit`."}
        std_error: {type: [number, 'null'], minimum: 0, description: "Its one-sigma standard error from the frame's fit, in the answer's `unit`; null for frames stored before standard errors were kept."}
        run_id: {$ref: '#/components/schemas/Id'}
        frame: {type: integer, minimum: 0, description: Frame index within the run.}
        method_version: {type: integer, minimum: 1, description: Version of the analysis method that produced the frame.}
      additionalProperties: false
    CoefficientHistory:
      type: object
      description: Frames that did not resolve the coefficient are not points of its history.
      required: [serial, axis, coefficient, unit, points, method_version, warnings]
      properties:
        serial: {$ref: '#/components/schemas/SerialString'}
        axis: {type: string}
        coefficient: {$ref: '#/components/schemas/Term'}
        unit: {$ref: '#/components/schemas/TermUnit'}
        points:
          type: array
          items: {$ref: '#/components/schemas/HistoryPoint'}
        method_version: {type: integer, minimum: 1, description: This server's analysis method version.}
        warnings:
          type: array
          items: {type: string}
          description: Says which runs of the history an older method produced.
      additionalProperties: false

    # ---------------------------------------------------------------- forecast
    LevelRatioTest:
      type: object
      description: Level-ratio admissibility test of GM(1,1).
      required: [n, lower, upper, ratios, failing, passes]
      properties:
        n: {type: integer, minimum: 0}
        lower: {type: number, description: 'e^(-2/(n+1)), dimensionless.'}
        upper: {type: number, description: 'e^(2/(n+1)), dimensionless.'}
        ratios:
          type: array
          description: x0(k-1)/x0(k) for k = 2..n (null where x0(k) = 0).
          items: {$ref: '#/components/schemas/NullableNumber'}
        failing:
          type: array
          items: {type: integer, minimum: 2}
          description: 1-based k whose ratio is outside the band.
        passes: {type: boolean}
    FitAccuracyFields:
      type: object
      required: [c_ratio, c_ratio_excl_first, p_small_error, grade, grade_label, grade_p, mape]
      properties:
        c_ratio:
          $ref: '#/components/schemas/NullableNumber'
          description: Posterior-variance ratio C = S2/S1 (dimensionless; null when infinite).
        c_ratio_excl_first:
          $ref: '#/components/schemas/NullableNumber'
          description: C over k = 2..n.
        p_small_error: {type: number, minimum: 0, maximum: 1, description: 'Small-error probability P.'}
        grade: {$ref: '#/components/schemas/Grade'}
        grade_label: {$ref: '#/components/schemas/GradeLabel'}
        grade_p: {$ref: '#/components/schemas/Grade'}
        mape:
          type: [number, 'null']
          description: Mean absolute percentage error, %; null if an actual value is 0.
    GradeLabel:
      type: string
      enum: [good, qualified, barely qualified, unqualified]
      description: The paper's Table 2 wording of the grade (1 good ... 4 unqualified).
    Validation:
      type: object
      description: Out-of-sample accuracy over the held-out points, predicted by the model fitted to the training part alone.
      required: [against, c_ratio, p_small_error, grade, grade_label, grade_p, mape, s1, s2, actual, graded_points, predicted, intervals, mae, baselines, skill, signal]
      properties:
        against: {type: string, enum: [raw, smoothed]}
        graded_points: {type: integer, minimum: 1, description: 'Held-out points C, P and the grades were computed from: every interval_basis.block-th (overlapping frames share noise, which would flatter them); mae and the baselines use all.'}
        c_ratio: {$ref: '#/components/schemas/NullableNumber'}
        p_small_error: {type: number, minimum: 0, maximum: 1}
        grade: {$ref: '#/components/schemas/Grade'}
        grade_label: {$ref: '#/components/schemas/GradeLabel'}
        grade_p: {$ref: '#/components/schemas/Grade'}
        intervals:
          anyOf:
            - $ref: '#/components/schemas/PredictionIntervals'
            - type: 'null'
        mae: {type: number, minimum: 0, description: 'Mean absolute error of predicted, coefficient unit.'}
        baselines:
          description: 'Naive forecasts of the holdout from the training part, each with its mean absolute error (coefficient unit); null against the smoothed series.'
          anyOf:
            - type: 'null'
            - type: object
              required: [mean, last, linear]
              properties:
                mean: {$ref: '#/components/schemas/BaselineError'}
                last: {$ref: '#/components/schemas/BaselineError'}
                linear: {$ref: '#/components/schemas/BaselineError'}
        skill: {type: [number, 'null'], description: '1 - mae / (smallest baseline mae), dimensionless; > 0 when the model beats every baseline.'}
        signal:
          description: 'C, P and grade against the signal under the held-out values (their standard errors removed, errors in variables: each spread split along the holdout''s least-squares line, the line''s part less its share of the noise, the rest counted where it stands out of the noise); null without standard errors (frames stored before migration 0006 have none).'
          anyOf:
            - type: 'null'
            - type: object
              required: [c_ratio, p_small_error, grade, grade_label]
              properties:
                c_ratio: {type: [number, 'null']}
                p_small_error: {type: [number, 'null'], minimum: 0, maximum: 1}
                grade: {$ref: '#/components/schemas/Grade'}
                grade_label: {$ref: '#/components/schemas/GradeLabel'}
        mape: {type: [number, 'null'], description: '%'}
        s1: {type: number, description: 'Std of the targets, coefficient unit.'}
        s2: {type: number, description: 'Std of the errors, coefficient unit.'}
        actual:
          type: array
          items: {type: number}
        predicted:
          type: array
          items: {$ref: '#/components/schemas/NullableNumber'}
    BaselineError:
      type: object
      required: [mae]
      properties:
        mae: {type: number, minimum: 0, description: 'Mean absolute error, coefficient unit.'}
    ImprovedDiagnostics:
      type: object
      description: Diagnostics of the improved model (wavelet anomaly repair, smoothing, level-ratio shift, residual correction).
      required: [anomalies, breakpoint_policy, modelled_from, repaired, smoothed, level_ratio, shift_constant, window, residual, residual_skipped, fit_vs_smoothed]
      properties:
        anomalies:
          type: object
          required: [outliers, breakpoints, sigma]
          properties:
            outliers: {type: array, items: {type: integer, minimum: 0}}
            breakpoints:
              type: array
              items:
                type: object
                required: [index, step]
                properties:
                  index: {type: integer, minimum: 0}
                  step: {type: number, description: 'Level change, coefficient unit.'}
            sigma: {type: number, description: 'Robust noise scale, coefficient unit.'}
        breakpoint_policy: {type: string, enum: [align, truncate]}
        modelled_from: {type: integer, minimum: 0}
        repaired: {type: array, items: {type: number}}
        smoothed:
          type: object
          required: [series, wavelet, level, sigma, thresholds]
          properties:
            series: {type: array, items: {type: number}}
            wavelet: {type: string}
            level: {type: integer, minimum: 0}
            sigma: {type: number}
            thresholds: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}}
        level_ratio:
          type: object
          required: [shift, before, after]
          properties:
            shift: {type: number}
            before: {$ref: '#/components/schemas/LevelRatioTest'}
            after: {$ref: '#/components/schemas/LevelRatioTest'}
        shift_constant: {type: number, description: 'Level-ratio shift c, coefficient unit.'}
        window: {type: integer, minimum: 4}
        residual: {type: [object, 'null']}
        residual_skipped:
          type: [object, 'null']
          properties:
            reason: {type: string, enum: [disabled, no_same_sign_tail, tail_model_rejected]}
        fit_vs_smoothed: {$ref: '#/components/schemas/FitAccuracyFields'}
    ForecastReport:
      description: |
        A grey forecast of one coefficient history. Every value (fitted,
        forecast, validation) is in the coefficient's `unit`; steps are
        frames, `step_s` seconds apart.
      allOf:
        - $ref: '#/components/schemas/FitAccuracyFields'
        - type: object
          required: [model, chosen_model, auto, n, n_train, holdout, horizon, a, b, fitted, forecast, intervals, interval_basis, threshold, level_ratio, positivity_shift, validation, validation_smoothed, improved, serial, axis, coefficient, unit, series, forecast_t, step_s]
          properties:
            model: {$ref: '#/components/schemas/Model'}
            chosen_model: {$ref: '#/components/schemas/ChosenModel'}
            auto:
              description: 'model=auto only: every candidate''s fit to the training part. criterion = chi2 / (dispersion block) + 1.5 parameters ln(n / block) (a stricter penalty than BIC''s; a shift or GM(1,1) is charged one parameter more), the smallest chosen; block = frame_s / step_s.'
              anyOf:
                - type: 'null'
                - type: object
                  required: [chosen, scores, dispersion, estimated_sd]
                  properties:
                    chosen: {$ref: '#/components/schemas/ChosenModel'}
                    scores:
                      type: array
                      items:
                        type: object
                        required: [model, chi2, parameters, criterion]
                        properties:
                          model: {$ref: '#/components/schemas/ChosenModel'}
                          chi2: {type: [number, 'null'], minimum: 0, description: 'Sum of squared standardised residuals (dimensionless); null when the model could not be fitted.'}
                          parameters: {type: integer, minimum: 1}
                          criterion: {type: [number, 'null']}
                    dispersion: {type: number, minimum: 1, description: 'The best fit''s chi2 per degree of freedom, at least 1.'}
                    estimated_sd: {type: [number, 'null'], minimum: 0, description: 'Per-point error estimated from first differences (coefficient unit) when the points have no standard errors.'}
            n: {type: integer, minimum: 4, description: History points (training part and holdout).}
            n_train: {type: integer, minimum: 4, description: Training points of the validation (n - holdout).}
            holdout: {type: integer, minimum: 0}
            horizon: {type: integer, minimum: 0, maximum: 1000}
            a: {type: [number, 'null'], description: 'Development coefficient of the GM(1,1) fitted to the whole history, 1/step; null for the line, the mean and the last value.'}
            b: {type: [number, 'null'], description: 'Grey input of the GM(1,1), coefficient unit.'}
            fitted:
              type: array
              description: In-sample values of the model fitted to the whole history, one per point.
              items: {$ref: '#/components/schemas/NullableNumber'}
            forecast:
              type: array
              description: '`horizon` values after the last point, from the model fitted to the whole history.'
              items: {$ref: '#/components/schemas/NullableNumber'}
            intervals: {$ref: '#/components/schemas/PredictionIntervals'}
            forecast_sd:
              type: array
              description: Standard deviation of the forecast at each step (the intervals' basis), coefficient unit.
              items: {$ref: '#/components/schemas/NullableNumber'}
            interval_basis:
              type: object
              required: [structural_sd, point_se_rms, replicates, block]
              properties:
                structural_sd: {type: number, minimum: 0, description: 'Standard deviation of the model''s structural misfit, coefficient unit.'}
                point_se_rms: {type: [number, 'null'], description: 'RMS standard error of the points, coefficient unit; null when none were given (the intervals are then those of a future measured value).'}
                replicates: {type: integer, minimum: 0, description: Bootstrap replicates that refitted.}
                block: {type: integer, minimum: 1, description: 'Points per frame length, ceil(frame_s / step_s) of the history''s runs (1 without overlap): the length of the resampled residual blocks, the thinning of C and P, and the divisor of auto''s chi2.'}
            threshold:
              description: Given `threshold`, the probability of exceeding it within the horizon and the first crossing (median over the bootstrap paths and its 10-90 % quantiles; indices count history points, the first forecast step being index n; null where that quantile has not crossed).
              anyOf:
                - type: 'null'
                - type: object
                  required: [value, p_exceed, first_crossing]
                  properties:
                    value: {type: number, description: Coefficient unit.}
                    p_exceed: {type: number, minimum: 0, maximum: 1}
                    first_crossing:
                      type: object
                      required: [index, t, lo, hi, t_lo, t_hi]
                      properties:
                        index: {type: [integer, 'null'], minimum: 0}
                        t: {anyOf: [{$ref: '#/components/schemas/Time'}, {type: 'null'}]}
                        lo: {type: [integer, 'null'], minimum: 0}
                        hi: {type: [integer, 'null'], minimum: 0}
                        t_lo: {anyOf: [{$ref: '#/components/schemas/Time'}, {type: 'null'}]}
                        t_hi: {anyOf: [{$ref: '#/components/schemas/Time'}, {type: 'null'}]}
            level_ratio: {$ref: '#/components/schemas/LevelRatioTest'}
            positivity_shift: {type: number, description: 'Classic model: constant added so that all values are positive, coefficient unit.'}
            validation:
              anyOf:
                - $ref: '#/components/schemas/Validation'
                - type: 'null'
            validation_smoothed:
              anyOf:
                - $ref: '#/components/schemas/Validation'
                - type: 'null'
            improved:
              anyOf:
                - $ref: '#/components/schemas/ImprovedDiagnostics'
                - type: 'null'
            serial: {$ref: '#/components/schemas/SerialString'}
            axis: {type: string}
            coefficient: {$ref: '#/components/schemas/Term'}
            unit: {$ref: '#/components/schemas/TermUnit'}
            series:
              type: array
              description: The history the model saw (after `last`), including the held-out points.
              items: {$ref: '#/components/schemas/HistoryPoint'}
            forecast_t:
              type: array
              description: Times of the `forecast` values (empty when the spacing is unknown).
              items: {$ref: '#/components/schemas/Time'}
            step_s:
              type: [number, 'null']
              description: Median spacing of the training points, s; null with fewer than two distinct times.

    # ------------------------------------------------------------------- fleet
    FleetRow:
      type: object
      required: [serial, axis, latest, forecast_at_horizon, grade, trend_a, first_step_over_threshold, risk, p_exceed, chosen_model]
      properties:
        serial: {$ref: '#/components/schemas/SerialString'}
        axis: {type: string}
        latest: {type: number, description: "Latest measured value, in the answer's `unit`."}
        forecast_at_horizon: {type: number, description: "Forecast `horizon` frames ahead, in the answer's `unit`."}
        grade:
          type: [integer, 'null']
          minimum: 1
          maximum: 4
        trend_a: {type: [number, 'null'], description: 'GM(1,1) development coefficient, 1/step (negative: growing).'}
        first_step_over_threshold:
          type: [integer, 'null']
          minimum: 1
          description: First forecast step (frame) at or over `threshold`; null without a threshold or crossing.
        risk: {type: number, description: forecast_at_horizon divided by the threshold (or by latest without one); dimensionless.}
        p_exceed:
          type: [number, 'null']
          minimum: 0
          maximum: 1
          description: With a threshold, the probability that the coefficient exceeds it within `horizon` frames (the largest single-step normal probability of the cached forecast and its standard deviation); null without a threshold or for forecasts cached before standard deviations were kept. Rows rank by it first.
        chosen_model:
          type: [string, 'null']
          enum: [classic, improved, linear, mean, shift, null]
          description: The model that made the forecast (for model=auto, the one auto chose for this gyro axis); null for forecasts cached before it was kept.
      additionalProperties: false
    Fleet:
      type: object
      required: [coefficient, unit, model, horizon, threshold, rows]
      properties:
        coefficient: {$ref: '#/components/schemas/Term'}
        unit: {$ref: '#/components/schemas/TermUnit'}
        model: {$ref: '#/components/schemas/Model'}
        horizon: {type: integer, minimum: 1, maximum: 120}
        threshold: {type: [number, 'null']}
        rows:
          type: array
          description: Riskiest first.
          items: {$ref: '#/components/schemas/FleetRow'}
      additionalProperties: false

    # ---------------------------------------------------------------- analysis
    AllanCurve:
      type: object
      description: Overlapping Allan deviation with 68.3 % bounds; one entry per averaging time.
      required: [tau_s, m, adev, adev_lo, adev_hi, n_terms, alpha, edf, n_phase]
      properties:
        tau_s: {type: array, items: {type: number}, description: 'Averaging times, s.'}
        m: {type: array, items: {type: integer, minimum: 1}, description: Averaging factors.}
        adev: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}, description: 'Allan deviation, deg/h.'}
        adev_lo: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}, description: 'Lower 68.3 % bound, deg/h.'}
        adev_hi: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}, description: 'Upper 68.3 % bound, deg/h.'}
        n_terms: {type: array, items: {type: integer, minimum: 0}}
        alpha: {type: array, items: {type: integer, minimum: -2, maximum: 2}, description: 'Power-law noise exponent of the band at each tau (2 white PM, 1 flicker PM, 0 white FM, -1 flicker FM, -2 random-walk FM); see the report''s `noise_types`.'}
        edf: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}, description: Equivalent degrees of freedom.}
        n_phase: {type: integer, minimum: 0}
    ReadOff:
      type: object
      description: IEEE 952 Annex C slope read-off; null where the curve does not reach the tau or slope needed.
      properties:
        n_at_1s: {type: [number, 'null'], description: 'N, deg/sqrt(h).'}
        k_at_3s: {type: [number, 'null'], description: 'K, deg/h/sqrt(h).'}
        b_flat_min: {type: [number, 'null'], description: 'B, deg/h.'}
        tau_at_min_s: {type: [number, 'null'], description: 'tau of the curve minimum, s.'}
        n_tangent: {type: [number, 'null'], description: 'N, deg/sqrt(h).'}
        k_tangent: {type: [number, 'null'], description: 'K, deg/h/sqrt(h).'}
    FitReport:
      type: object
      required: [coefficients, std_error, interval_68, unresolved, selected_terms, dispersion, discrepancy, readoff, iterations, converged, weighting, fitted_adev, relative_residual_rms]
      properties:
        coefficients:
          $ref: '#/components/schemas/Coefficients'
          description: The coefficients to quote, from the weighted five-term fit.
        std_error:
          anyOf:
            - $ref: '#/components/schemas/NullableCoefficients'
            - type: 'null'
        interval_68: {$ref: '#/components/schemas/Intervals'}
        unresolved: {$ref: '#/components/schemas/Unresolved'}
        selected_terms:
          type: array
          items: {$ref: '#/components/schemas/Term'}
          description: Terms kept in the fitted model (a kept term may still be unresolved).
        dispersion: {type: number, description: "Inflation of independent-point statistics on this grid (1 + points per octave), used by term selection and the goodness-of-fit test; the standard errors use the full cross-tau correlation instead."}
        discrepancy: {type: number, minimum: 0, description: 'Relative model discrepancy delta (dimensionless; 0 when the curve passes the goodness-of-fit test): added in quadrature to every point''s relative scatter in the weights and the standard errors.'}
        gauss_markov:
          description: 'The Gauss-Markov (exponentially correlated) alternative whose model uncertainty std_error and interval_68 include, weighted by its Akaike weight; null when not tried (frames) or when no correlation time gives it a positive amplitude.'
          anyOf:
            - type: 'null'
            - type: object
              required: [sigma, correlation_time_s, akaike_weight]
              properties:
                sigma: {type: number, minimum: 0, description: 'Standard deviation of the process, deg/h.'}
                correlation_time_s: {type: number, exclusiveMinimum: 0, description: 'Correlation time, s.'}
                akaike_weight: {type: number, minimum: 0, maximum: 1, description: 'Akaike weight of the alternative against the five-term fit (dimensionless).'}
        output_filter:
          description: 'The first-order low-pass output filter the whole-run fit found and shaped the white-noise term with (tried only when the curve fails the goodness-of-fit test); null when not tried (frames) or not supported by the curve.'
          anyOf:
            - type: 'null'
            - type: object
              required: [time_constant_s, cutoff_hz]
              properties:
                time_constant_s: {type: number, exclusiveMinimum: 0, description: 'Time constant, s.'}
                cutoff_hz: {type: number, exclusiveMinimum: 0, description: 'Cut-off frequency 1 / (2 pi T), Hz.'}
        readoff: {$ref: '#/components/schemas/ReadOff'}
        iterations: {type: integer, minimum: 0}
        converged: {type: boolean}
        weighting: {type: string, enum: [measured, input_edf, model_edf]}
        fitted_adev: {type: array, items: {$ref: '#/components/schemas/NullableNumber'}, description: 'Model Allan deviation at each tau, deg/h.'}
        relative_residual_rms: {$ref: '#/components/schemas/NullableNumber'}
    FrameReport:
      type: object
      required: [index, start_s, end_s, centre_s, coefficients, std_error, interval_68, selected_terms, unresolved]
      properties:
        index: {type: integer, minimum: 0}
        start_s: {type: number, description: 'Start from the run start, s.'}
        end_s: {type: number, description: 'End, s.'}
        centre_s: {type: number, description: 'Centre, s.'}
        coefficients: {$ref: '#/components/schemas/Coefficients'}
        std_error:
          anyOf:
            - $ref: '#/components/schemas/NullableCoefficients'
            - type: 'null'
        interval_68: {$ref: '#/components/schemas/Intervals'}
        selected_terms:
          type: array
          items: {$ref: '#/components/schemas/Term'}
        unresolved: {$ref: '#/components/schemas/Unresolved'}
    AxisReport:
      type: object
      required: [name, allan, coefficients, fit, frames]
      properties:
        name: {type: string}
        allan: {$ref: '#/components/schemas/AllanCurve'}
        coefficients: {$ref: '#/components/schemas/Coefficients'}
        fit: {$ref: '#/components/schemas/FitReport'}
        frames:
          type: array
          items: {$ref: '#/components/schemas/FrameReport'}
    AnalysisReport:
      type: object
      description: The analysis of one run, as `gyrocast analyze` prints it.
      required: [method, sample_rate_hz, n_samples, duration_s, input, units, labels, frame_s, step_s, axes, warnings]
      properties:
        method:
          type: object
          description: The analysis method that produced every number of the report.
          required: [version, name]
          properties:
            version: {type: integer, minimum: 1}
            name: {type: string}
          additionalProperties: false
        warnings:
          type: array
          items: {type: string}
          description: What the analysis could not do and why, e.g. which terms are not resolved.
        sample_rate_hz: {type: number, exclusiveMinimum: 0, description: Hz.}
        n_samples: {type: integer, minimum: 1}
        duration_s: {type: number, description: s.}
        input:
          type: object
          required: [kind, unit]
          properties:
            kind: {$ref: '#/components/schemas/InputKind'}
            unit: {$ref: '#/components/schemas/Unit'}
        units:
          type: object
          description: The unit of every number of the report, by field name.
          required: [sample_rate_hz, duration_s, tau_s, adev, Q, N, B, K, R, frame_s]
          additionalProperties: {type: string}
        labels:
          type: object
          description: What each of the N values of the report is, by field path, so that an engineer knows which to quote (`fit.coefficients.N`).
          additionalProperties: {type: string}
        frame_s: {type: number, exclusiveMinimum: 0, description: 'Frame length, s.'}
        step_s: {type: number, exclusiveMinimum: 0, description: 'Step between frame starts, s.'}
        noise_types:
          type: string
          enum: [model, data]
          description: 'Where the noise type (`alpha`), and so the EDF and 68.3 % band, of each tau of `allan` came from. model: the data''s type where at least 30 averages identify it (lag-1 autocorrelation); with fewer, the B1 ratio''s type if a term of the fitted model with that type holds at least 20 % of the AVAR there, else the type of the dominant term. data: the data''s type at every tau, as Stable32 reports it (`gyrocast analyze --noise-types data`). Uploads are analysed with model. Absent in analyses made before method version 6.'
        axes:
          type: array
          items: {$ref: '#/components/schemas/AxisReport'}
        timing:
          type: object
          description: Present when the recording had a time column (a CSV's, or a bag's header stamps).
          required: [measured_rate_hz, rate_source, starts_at_unix_s, gaps]
          properties:
            measured_rate_hz: {type: number, description: 'Sample rate from the time column, Hz: the median step when a rate was given, else the rate used (see sample_rate_hz).'}
            rate_source:
              type: string
              enum: [declared, time_column]
              description: Where the sample rate came from.
            starts_at_unix_s:
              type: [number, 'null']
              description: The column's first time as a Unix time, s, when it reads as one (1973 to 2286); else null.
            gaps:
              type: array
              items:
                type: object
                required: [after_s, length_s]
                properties:
                  after_s: {type: number, description: 'Time of the last sample before the gap, s after the first sample.'}
                  length_s: {type: number, description: s.}
            jitter_rms_s: {type: number, description: 'RMS of the time steps'' departures from the sample period, over the steps that are not gaps, s. Above 5 % of the period a warning says so. Absent in analyses stored before gyrocast reported jitter.'}
            jitter_max_s: {type: number, description: 'The largest such departure, s.'}
