-- belief_context: one row per connected player per show: the columns belief predicates of the domain file may use (own state, the believed ball, the nearest believed agents, offside reference, landmarks), all in the player's own frame and from its world model only.
{#- The column names are listed in belief_context.columns.toml (plus the landmark columns); a test checks this
    view has each, so a predicate that validates also runs. Everything about other objects comes from world_model:
    the ball where the agent last saw it, the players whose team it knew at their last sighting where it last saw
    them (markings, the offside reference and who is nearest the ball are computed among those). The omniscient
    version of the same columns is belief_context_oracle. #}
with

own_frame as (select * from {{ ref('own_frame') }}),
player_type as (select * from {{ ref('player_type') }}),
match_param as (select * from {{ ref('match_param') }}),
world_model as (select * from {{ ref('world_model') }}),

own as (
    select
        o.* exclude (ball_x, ball_y, ball_vx, ball_vy),
        coalesce(t.kickable_margin, 0.7) + coalesce(t.player_size, 0.3) + m.ball_size as kickable_area,
        m.goal_width,
    from own_frame as o
    inner join match_param as m using (log_id)
    left join player_type as t on t.log_id = o.log_id and t.id = o.player_type
),

believed_ball as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        seen as ball_visible,
        x as ball_x,
        y as ball_y,
        vx as ball_vx,
        vy as ball_vy,
    from world_model
    where object_kind = 'ball'
),

-- the believed players of each team, nearest first
believed_players as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        list_sort(list(struct_pack(d := distance, x := x, y := y)) filter (where object_kind = 'teammate'))
            as teammates,
        list(struct_pack(x := x, y := y)) filter (where object_kind = 'opponent') as opponents,
        min(distance) filter (where object_kind = 'opponent') as nearest_opponent_dist,
        min(distance) filter (where object_kind = 'teammate') as nearest_teammate_dist,
        list_sort(list(x) filter (where object_kind = 'opponent'), 'DESC')[2] as second_last_opponent_x,
    from world_model
    where object_kind in ('teammate', 'opponent') and team_known and x is not null
    group by log_id, cycle, stopped, observer_side, observer_unum
),

-- each believed teammate's distance to its nearest believed opponent: how closely it is marked
marked as (
    select
        p.*,
        b.ball_visible,
        b.ball_x,
        b.ball_y,
        b.ball_vx,
        b.ball_vy,
        list_transform(
            coalesce(p.teammates, []),
            lambda t: coalesce(list_min(list_transform(
                coalesce(p.opponents, []), lambda o: sqrt(power(o.x - t.x, 2) + power(o.y - t.y, 2))
            )), 1.0e9)
        ) as marking,
        list_min(list_transform(
            coalesce(p.teammates, []), lambda t: sqrt(power(b.ball_x - t.x, 2) + power(b.ball_y - t.y, 2))
        )) as teammate_ball_dist,
        list_min(list_transform(
            coalesce(p.opponents, []), lambda o: sqrt(power(b.ball_x - o.x, 2) + power(b.ball_y - o.y, 2))
        )) as opponent_ball_dist,
    from believed_ball as b
    full outer join believed_players as p using (log_id, cycle, stopped, side, unum)
),

final as (
    select
        o.log_id,
        o.cycle,
        o.stopped,
        o.side,
        o.unum,
        o.is_goalie,
        o.playmode,
        o.x,
        o.y,
        o.vx,
        o.vy,
        o.body,
        o.neck,
        o.face,
        o.stamina,
        o.kickable_area,
        k.ball_x,
        k.ball_y,
        k.ball_vx,
        k.ball_vy,
        coalesce(k.ball_visible, false) as ball_visible,
        k.nearest_opponent_dist,
        k.nearest_teammate_dist,
        k.teammates[1].d as nearest_perceived_teammate_dist,
        case when k.marking[1] < 1.0e9 then k.marking[1] end as nearest_perceived_teammate_marking_dist,
        coalesce(len(list_filter(k.marking, lambda m: m >= {{ domain.landmarks.open_for_pass_distance }})), 0)
            as perceived_open_teammates,
        k.second_last_opponent_x,
        case when k.ball_x is not null then
            least(
                sqrt(power(k.ball_x - o.x, 2) + power(k.ball_y - o.y, 2)),
                coalesce(k.teammate_ball_dist, 1.0e9)
            ) <= coalesce(k.opponent_ball_dist, 1.0e9)
        end as nearest_to_ball_is_own_team,
        o.goal_width,
        {%- for lm in domain.compiled.landmarks %}
        cast({{ lm.sql }} as double) as {{ lm.name }},
        {%- endfor %}
    from own as o
    left join marked as k using (log_id, cycle, stopped, side, unum)
)

select * from final
