-- ball_touch: one row per executed touch of the ball (kick, tackle that hit the ball, goalie catch), in log order.
-- build: table, incremental by log_id
-- The executed rows of touch_attempt (missed attempts stay there). `touch_no` numbers the touches of a log by the show
-- where they took effect; `simultaneous` counts the other touches that took effect in the same step (two players
-- kicking the same ball), which the look-ahead skips: the next touch is the first one in a later show.
-- Where the ball was (ball_x, ball_y) is read on the decision show, the velocity after the touch on the next show
-- (moved and decayed once by the server, as the rcg writes it).
with

touch_attempt as (select * from {{ ref('touch_attempt') }}),

executed as (
    select * from touch_attempt where not missed
),

final as (
    select
        log_id,
        row_number() over (partition by log_id order by show_no, side, unum, kind) as touch_no,
        kind,
        side,
        unum,
        team,
        is_goalie,
        cycle,
        stopped,
        exec_cycle,
        exec_stopped,
        decision_show_no,
        show_no,
        playmode,
        exec_playmode,
        x,
        y,
        ball_x,
        ball_y,
        ball_x_after,
        ball_y_after,
        ball_vx_after,
        ball_vy_after,
        ball_speed_after,
        count(*) over (partition by log_id, show_no) - 1 as simultaneous,
    from executed
)

select * from final
