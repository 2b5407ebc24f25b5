-- team_summary: one row per match and side; what RoboCup log analysers print, from the fast-forward views, in one query.
-- goals: the goal_<side> play modes of the game record (so an own goal counts for the side it was awarded to);
-- shots: kicks labelled as on target (domain.goals.summary.on_target) plus kicks whose path meets the goal line within
-- the posts +- shot_wide_margin and that the opponent or a stoppage ended (lost, out, none); passes_completed: the
-- pass labels; passes_tried adds the lost kicks whose ball travelled at least failed_pass_min_distance (a dribble
-- stolen at the foot is not a pass); possession by touches: share of the match's executed touches; possession by time:
-- share of the play_on shows whose last touch so far was the side's (a show where both sides touched keeps the
-- earlier owner). Shares are NULL when the match has no touch at all.
{%- import 'macros/labels.sql' as labels %}
with

env_state as (select * from {{ ref('env_state') }}),
agent_state as (select * from {{ ref('agent_state') }}),
ball_touch as (select * from {{ ref('ball_touch') }}),
kick_outcome as (select * from {{ ref('kick_outcome') }}),
tackle_outcome as (select * from {{ ref('tackle_outcome') }}),

side_team as (
    select log_id, side, min(team) as team,
    from agent_state
    group by log_id, side
),

goal as (
    select log_id, right(playmode, 1) as side, count(*) as goals,
    from (
        select log_id, playmode, lag(playmode) over (partition by log_id order by show_no) as previous_playmode,
        from env_state
    )
    where playmode in ('goal_l', 'goal_r') and playmode is distinct from previous_playmode
    group by log_id, right(playmode, 1)
),

kick_count as (
    select
        log_id,
        side,
        count(*) as kicks,
        count(*) filter (where label in ({{ labels.literals(domain.goals.summary.on_target) }})
            or (path_near_goal and label in ({{ labels.literals(domain.goals.summary.shot_ended) }}))) as shots,
        count(*) filter (where label in ({{ labels.literals(domain.goals.summary.on_target) }})) as on_target_shots,
        count(*) filter (where label in ({{ labels.literals(domain.goals.summary.passes) }})) as passes_completed,
        count(*) filter (where label in ({{ labels.literals(domain.goals.summary.lost) }})
            and next_distance >= {{ domain.goals.failed_pass_min_distance }}) as passes_failed,
        count(*) filter (where label in ({{ labels.literals(domain.goals.summary.lost) }})) as kicks_lost,
        count(*) filter (where label in ({{ labels.literals(domain.goals.summary.out) }})) as outs,
    from kick_outcome
    group by log_id, side
),

tackle_count as (
    select
        log_id,
        side,
        count(*) as tackles,
        count(*) filter (where label in ({{ labels.literals(domain.goals.summary.tackles_won) }})) as tackles_won,
    from tackle_outcome
    group by log_id, side
),

touch_count as (
    select
        log_id,
        side,
        count(*) as touches,
        count(*) / sum(count(*)) over (partition by log_id) as possession_touch_share,
    from ball_touch
    group by log_id, side
),

touch_show as (
    -- the side that touched the ball in a show, NULL when both did
    select log_id, show_no, case when min(side) = max(side) then min(side) end as side,
    from ball_touch
    group by log_id, show_no
),

owner as (
    select
        e.log_id,
        e.playmode,
        last_value(t.side ignore nulls) over (
            partition by e.log_id order by e.show_no rows between unbounded preceding and current row
        ) as owner_side,
    from env_state as e
    left join touch_show as t
        on t.log_id = e.log_id and t.show_no = e.show_no
),

time_count as (
    select
        log_id,
        owner_side as side,
        count(*) as play_on_shows_owned,
        count(*) / sum(count(*)) over (partition by log_id) as possession_time_share,
    from owner
    where playmode = 'play_on' and owner_side is not null
    group by log_id, owner_side
),

final as (
    select
        s.log_id,
        s.side,
        s.team,
        coalesce(g.goals, 0) as goals,
        coalesce(k.shots, 0) as shots,
        coalesce(k.on_target_shots, 0) as on_target_shots,
        coalesce(k.passes_completed, 0) + coalesce(k.passes_failed, 0) as passes_tried,
        coalesce(k.passes_completed, 0) as passes_completed,
        coalesce(u.possession_touch_share, case when sum(u.touches) over (partition by s.log_id) > 0 then 0.0 end)
            as possession_touch_share,
        coalesce(
            c.possession_time_share, case when sum(c.play_on_shows_owned) over (partition by s.log_id) > 0 then 0.0 end
        ) as possession_time_share,
        coalesce(k.kicks_lost, 0) as kicks_lost,
        coalesce(k.outs, 0) as outs,
        coalesce(t.tackles_won, 0) as tackles_won,
        coalesce(k.kicks, 0) as kicks,
        coalesce(t.tackles, 0) as tackles,
        coalesce(u.touches, 0) as touches,
        coalesce(c.play_on_shows_owned, 0) as play_on_shows_owned,
    from side_team as s
    left join goal as g on g.log_id = s.log_id and g.side = s.side
    left join kick_count as k on k.log_id = s.log_id and k.side = s.side
    left join tackle_count as t on t.log_id = s.log_id and t.side = s.side
    left join touch_count as u on u.log_id = s.log_id and u.side = s.side
    left join time_count as c on c.log_id = s.log_id and c.side = s.side
)

select * from final
